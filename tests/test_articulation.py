"""Articulation pieces: every variant runs and trains, consensus and the geometric stage recover joints."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from houseditto.assets.scene_spec import load_scene
from houseditto.conventions import axis_angle_error, axis_position_error_at_part
from houseditto.eval.metrics import iou, joint_errors
from houseditto.models.articulation import VARIANTS, ArticulationNet, ArticulationNetConfig, articulation_loss
from houseditto.pipeline.consensus import consensus
from houseditto.pipeline.geometric import GeometryConfig, geometric_only, refine_with_geometry
from houseditto.sim.gripper import FloatingBallGripper
from houseditto.sim.oracle import opening_grasps, part_front_normal
from houseditto.sim.sensing import observe_object
from houseditto.sim.world import PyBulletWorld
from houseditto.types import JointEstimate, JointSource

SMALL = dict(levels=((64, (0.1,), (8,), ((16, 16),)), (16, (0.4,), (8,), ((32, 32),))),
             fp_widths=((32,), (32,)), attention_heads=2, head_width=16)


def _batch(b=2, n=128):
    g = torch.Generator().manual_seed(0)
    before = torch.rand(b, n, 6, generator=g) - 0.5
    mobile = (before[..., 1] > 0).float()
    after = before.clone()
    after[..., 0] += 0.2 * mobile
    return {"before": before, "after": after, "before_mobile": mobile, "after_mobile": mobile,
            "contact_before": torch.zeros(b, 3), "contact_after": torch.tensor([[0.2, 0.0, 0.0]] * b),
            "axis": torch.tensor([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), "pivot": torch.zeros(b, 3),
            "state": torch.tensor([-0.2, 0.5]), "joint_type": torch.tensor([0, 1])}


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_runs_and_its_loss_falls(variant):
    torch.manual_seed(0)
    net = ArticulationNet(ArticulationNetConfig(variant=variant, **SMALL))
    batch = _batch()
    opt = torch.optim.Adam(net.parameters(), 3e-3)
    losses = []
    for _ in range(15):
        out = net(batch["before"], batch["after"], batch["contact_before"], batch["contact_after"])
        loss, _ = articulation_loss(out, batch, variant)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert out["seg_before"].shape == (2, 128)
    assert np.isfinite(losses).all() and losses[-1] < 0.7 * losses[0]


def test_consensus_of_perfect_dense_outputs():
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-0.3, 0.3, (500, 3))
    mobile = xyz[:, 0] > 0
    axis, pivot = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.1, 0.0])
    foot = pivot + np.outer((xyz - pivot) @ axis, axis)
    out = {"seg_before": np.where(mobile, 8.0, -8.0), "seg_after": np.where(mobile, 8.0, -8.0),
           "type_logits": np.tile([-3.0, 3.0], (500, 1)),
           "axis": np.tile(axis, (500, 1)) * np.where(rng.random(500) < 0.3, -1, 1)[:, None]
           + rng.normal(0, 0.05, (500, 3)),
           "offset": foot - xyz, "state": np.full(500, 0.7)}
    est = consensus(xyz, xyz, out)
    assert est.joint_type == "revolute" and est.state == pytest.approx(0.7)
    assert np.rad2deg(axis_angle_error(est.axis, axis)) < 2.0
    assert axis_position_error_at_part(xyz[mobile].mean(0), pivot, axis, est.pivot, est.axis) < 0.01
    assert iou(est.mobile_before, mobile) == 1.0


@pytest.fixture(scope="module")
def pulled_door(tmp_path_factory):
    from houseditto.assets.apartment import write_object_scene

    path = write_object_scene("pantry", 4, tmp_path_factory.mktemp("pantry"))
    with PyBulletWorld(load_scene(path)) as world:
        joint = world.joints[0]
        before = observe_object(world, joint.part_centre, part_front_normal(world, joint))
        point, normal, direction = opening_grasps(before, 0, joint)[0]
        res = FloatingBallGripper(world).pull(point, normal, direction, 0.3)
        after = observe_object(world, joint.part_centre, part_front_normal(world, joint))
    return joint, before, after, res


def _poor_network_estimate(pulled_door):
    """(poor, true masks (mb, ma), clouds (b, a) float64): a revolute network estimate of the pulled
    door, its axis 11° off and its pivot 0.1 m off on each axis, with the door's true mobile masks."""
    joint, before, after, _ = pulled_door
    mb, ma = before.cloud.truth.part_index == 0, after.cloud.truth.part_index == 0
    poor = JointEstimate("revolute", np.array([0.2, 0.0, 1.0]) / np.linalg.norm([0.2, 0, 1]), joint.pivot + 0.1,
                         0.3, mb, ma, "network", 0.9)
    return poor, (mb, ma), (before.cloud.xyz.astype(np.float64), after.cloud.xyz.astype(np.float64))


def test_geometric_stage_corrects_a_poor_network_estimate(pulled_door):
    joint, _, _, res = pulled_door
    poor, (mb, ma), (b, a) = _poor_network_estimate(pulled_door)
    est = refine_with_geometry(poor, b, a, res.observed.contact_before, res.observed.contact_after)
    assert est.source == JointSource.GEOMETRY
    err = joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                       joint.part_centre, mb, ma)
    assert err["axis_deg"] < 1.0 and err["pos_part_m"] < 0.02 and err["state_err"] < 1.0


def test_candidate_fits_side_by_side_give_the_one_thread_estimate(pulled_door):
    from houseditto.threads import compute_threads, limit_threads

    res = pulled_door[3]
    poor, _, (b, a) = _poor_network_estimate(pulled_door)
    c0, c1 = res.observed.contact_before, res.observed.contact_after
    estimates = []
    try:
        for threads in (1, 2):
            limit_threads(threads)
            assert compute_threads() == threads
            estimates.append(refine_with_geometry(poor, b, a, c0, c1))
    finally:
        limit_threads(1)
    one, two = estimates
    assert one.source == two.source == JointSource.GEOMETRY
    assert np.array_equal(one.axis, two.axis) and np.array_equal(one.pivot, two.pivot) and one.state == two.state
    assert np.array_equal(one.mobile_before, two.mobile_before) and np.array_equal(one.mobile_after, two.mobile_after)


def test_estimates_sharing_a_fit_memo_are_the_estimates_without_it(pulled_door):
    """Two network estimates of one interaction and the classical fit share the change-detection
    candidate's fit through a FitMemo: fitted once, and every estimate is the one made without it."""
    from dataclasses import replace

    from houseditto.pipeline.geometric import FitMemo

    res = pulled_door[3]
    poor, (mb, _), (b, a) = _poor_network_estimate(pulled_door)
    other = replace(poor, mobile_before=np.roll(mb, 50), axis=np.array([0.0, 0.2, 1.0]) / np.hypot(0.2, 1.0))
    c0, c1 = res.observed.contact_before, res.observed.contact_after
    memo = FitMemo()
    shared = [refine_with_geometry(poor, b, a, c0, c1, memo=memo), refine_with_geometry(other, b, a, c0, c1, memo=memo),
              geometric_only(b, a, c0, c1, memo=memo)]
    alone = [refine_with_geometry(poor, b, a, c0, c1), refine_with_geometry(other, b, a, c0, c1),
             geometric_only(b, a, c0, c1)]
    assert memo.asked == 5 and memo.answered == 2  # the changed points' fit, made for the first estimate
    for x, y in zip(shared, alone, strict=True):
        assert x.source == y.source and x.joint_type == y.joint_type and x.state == y.state
        assert np.array_equal(x.axis, y.axis) and np.array_equal(x.pivot, y.pivot)
        assert np.array_equal(x.mobile_before, y.mobile_before) and np.array_equal(x.mobile_after, y.mobile_after)


def test_an_unaccepted_fit_replaces_a_network_motion_that_explains_less(pulled_door):
    """With acceptance out of reach, the fit still wins against a wrong network motion (marked
    unaccepted), and loses to a network motion that explains the change as well as it does."""
    joint, _, _, res = pulled_door
    poor, (mb, ma), (b, a) = _poor_network_estimate(pulled_door)
    strict = GeometryConfig(max_rmse_m=1e-6)
    delta = res.truth.joint_deltas[joint.name]
    right = JointEstimate("revolute", joint.axis * np.sign(delta), joint.pivot, abs(delta), mb, ma, "network", 0.9)
    c0, c1 = res.observed.contact_before, res.observed.contact_after
    fitted = refine_with_geometry(poor, b, a, c0, c1, strict)
    assert fitted.source == JointSource.UNACCEPTED_FIT
    err = joint_errors(fitted, joint.joint_type, joint.axis, joint.pivot, delta, joint.part_centre, mb, ma)
    assert err["axis_deg"] < 1.0 and err["pos_part_m"] < 0.02
    kept = refine_with_geometry(right, b, a, c0, c1, strict)
    assert kept.source == JointSource.NETWORK and np.allclose(kept.axis, right.axis)


def test_classical_baseline_segments_and_fits_without_a_network(pulled_door):
    joint, before, after, res = pulled_door
    mb, ma = before.cloud.truth.part_index == 0, after.cloud.truth.part_index == 0
    est = geometric_only(before.cloud.xyz, after.cloud.xyz, res.observed.contact_before, res.observed.contact_after)
    err = joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                       joint.part_centre, mb, ma)
    assert err["type_ok"] and err["axis_deg"] < 3.0 and err["iou"] > 0.6


def test_known_cameras_recover_a_drawer_pulled_out_of_the_after_view(tmp_path):
    """The after view keeps the cameras of the before view: a drawer pulled 30 cm toward them leaves
    its lower front and tray unmatched. With the cameras known, the places seen empty widen the part."""
    from houseditto.assets.apartment import write_object_scene

    with PyBulletWorld(load_scene(write_object_scene("base_cabinet", 0, tmp_path))) as world:
        joint = world.joints[0]
        assert joint.is_prismatic
        before = observe_object(world, joint.part_centre, part_front_normal(world, joint))
        point, normal, direction = opening_grasps(before, 0, joint)[0]
        res = FloatingBallGripper(world).pull(point, normal, direction, 0.3)
        after = observe_object(world, joint.part_centre, part_front_normal(world, joint))
    mb, ma = before.cloud.truth.part_index == 0, after.cloud.truth.part_index == 0
    errors = []
    for eyes in (None, (before.camera_eyes, after.camera_eyes)):
        est = geometric_only(before.cloud.xyz, after.cloud.xyz, res.observed.contact_before,
                             res.observed.contact_after, eyes=eyes)
        errors.append(joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                                   joint.part_centre, mb, ma))
    blind, seeing = errors
    assert seeing["axis_deg"] < 1.0 and abs(seeing["axis_deg"] - blind["axis_deg"]) < 0.05  # the fit is the same
    assert seeing["iou"] > 0.7 and seeing["iou"] > blind["iou"] + 0.15


def test_a_sliding_panel_is_segmented_whole_wherever_it_is_grasped(tmp_path):
    """A sliding wardrobe's panel moves along its own plane: only its two end strips change, it
    reaches past the view, and sliding over the fixed panel makes that panel look carried along
    itself. With the cameras known the whole panel, and not the fixed one, is the part."""
    from houseditto.assets.apartment import write_object_scene
    from houseditto.sim.gripper import pull_directions

    ious = []
    for seed in (1, 2):
        with PyBulletWorld(load_scene(write_object_scene("sliding_wardrobe", seed, tmp_path / str(seed)))) as world:
            joint, start = world.joints[0], world.save_state()
            n = part_front_normal(world, joint)
            probe = observe_object(world, joint.part_centre, n).cloud
            panel = probe.xyz[probe.truth.part_index == 0].astype(np.float64)
            for p in panel[np.random.default_rng(seed).choice(len(panel), 3, replace=False)]:
                world.restore_state(start)
                before = observe_object(world, p, n)
                res = FloatingBallGripper(world).pull(p, n, pull_directions(n)["left"], 0.3)
                after = observe_object(world, p, n)
                assert abs(res.truth.joint_deltas[joint.name]) > 0.25
                est = geometric_only(before.cloud.xyz, after.cloud.xyz, res.observed.contact_before,
                                     res.observed.contact_after, eyes=(before.camera_eyes, after.camera_eyes))
                err = joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                                   joint.part_centre, before.cloud.truth.part_index == 0,
                                   after.cloud.truth.part_index == 0)
                assert err["axis_deg"] < 0.5
                ious.append(err["iou"])
    assert np.mean(ious) > 0.93 and min(ious) > 0.85, ious


def test_a_drawer_is_segmented_without_the_carcass_it_slides_in(tmp_path):
    """Pulled from closed and pulled again when open: the tray, sides and back panel are the part;
    the carcass walls, top and the cavity the drawer leaves are not."""
    from houseditto.assets.apartment import write_object_scene

    ious = []
    with PyBulletWorld(load_scene(write_object_scene("drawer_chest", 1, tmp_path))) as world:
        start = world.save_state()
        for p, joint in enumerate(world.joints[:2]):
            world.restore_state(start)
            probe = observe_object(world, joint.part_centre, part_front_normal(world, joint))
            point, normal, direction = opening_grasps(probe, p, joint)[0]
            for distance in (0.2, 0.15):  # the robot's view: centred on the grasp, from closed, then from open
                before = observe_object(world, point, normal)
                res = FloatingBallGripper(world).pull(point, normal, direction, distance)
                after = observe_object(world, point, normal)
                assert abs(res.truth.joint_deltas[joint.name]) > 0.05
                est = geometric_only(before.cloud.xyz, after.cloud.xyz, res.observed.contact_before,
                                     res.observed.contact_after, eyes=(before.camera_eyes, after.camera_eyes))
                err = joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                                   joint.part_centre, before.cloud.truth.part_index == p,
                                   after.cloud.truth.part_index == p)
                assert err["axis_deg"] < 1.0
                ious.append(err["iou"])
                point = np.asarray(res.observed.contact_after)
    assert min(ious) > 0.85 and np.mean(ious) > 0.9, ious


def test_a_door_is_segmented_without_the_shelves_its_opening_reveals(tmp_path):
    """Behind an opened door the cabinet's shelves come into view; turned back by the door's motion
    some land within the loose tolerance of the closed door — but crosswise, so they stay static."""
    from houseditto.assets.apartment import write_object_scene

    with PyBulletWorld(load_scene(write_object_scene("base_cabinet", 0, tmp_path))) as world:
        start = world.save_state()
        for p, joint in enumerate(world.joints):
            if joint.is_prismatic:
                continue
            world.restore_state(start)
            probe = observe_object(world, joint.part_centre, part_front_normal(world, joint))
            point, normal, direction = opening_grasps(probe, p, joint)[0]
            before = observe_object(world, point, normal)
            res = FloatingBallGripper(world).pull(point, normal, direction, 0.3)
            after = observe_object(world, point, normal)
            est = geometric_only(before.cloud.xyz, after.cloud.xyz, res.observed.contact_before,
                                 res.observed.contact_after, eyes=(before.camera_eyes, after.camera_eyes))
            truth = after.cloud.truth.part_index == p
            err = joint_errors(est, joint.joint_type, joint.axis, joint.pivot, res.truth.joint_deltas[joint.name],
                               joint.part_centre, before.cloud.truth.part_index == p, truth)
            assert err["axis_deg"] < 0.5 and err["iou"] > 0.88, err
            assert (est.mobile_after & ~truth).sum() < 0.1 * (est.mobile_after & truth).sum()


def test_a_flat_door_fit_spun_in_its_plane_is_refit_about_a_hinge_in_the_plane(pulled_door):
    """A featureless flat front fits almost as well turned in its own plane about the contact (a spin
    the surfaces barely pin down): such a fit's axis leaves the door's plane, and the stage refits it
    from the swing, back to the true hinge; a fit already about an in-plane axis is left alone."""
    from scipy.spatial.transform import Rotation

    from houseditto.geometry import IcpResult
    from houseditto.pipeline.geometric.evidence import segmentation_cache
    from houseditto.pipeline.geometric.fit import _in_plane_refit, explained_fraction

    joint, before, after, res = pulled_door
    cfg = GeometryConfig()
    b, a = before.cloud.xyz.astype(np.float64), after.cloud.xyz.astype(np.float64)
    mb = before.cloud.truth.part_index == 0
    c0, c1 = np.asarray(res.observed.contact_before, np.float64), np.asarray(res.observed.contact_after, np.float64)
    delta = res.truth.joint_deltas[joint.name]
    r_true = Rotation.from_rotvec(joint.axis * delta).as_matrix()
    t_true = c1 - r_true @ c0  # the true rotation, anchored at the contact
    _, _, vt = np.linalg.svd(b[mb] - b[mb].mean(axis=0), full_matrices=False)
    spin = Rotation.from_rotvec(vt[-1] * np.deg2rad(30.0)).as_matrix()  # 30° in the door's plane about c0
    r_spun = r_true @ spin
    spun = IcpResult(r_spun, c1 - r_spun @ c0, 0.004, 0.9, 20)
    true = IcpResult(r_true, t_true, 0.004, 0.9, 20)
    args = (c0, c1, explained_fraction(b, a, c0, cfg), cfg, segmentation_cache(b, a, cfg), (c0, c1, cfg.anchor_weight))
    def axis_deg(r):
        axis = Rotation.from_matrix(r).as_rotvec()
        return np.rad2deg(axis_angle_error(axis / np.linalg.norm(axis), joint.axis))

    assert axis_deg(r_spun) > 20.0
    refit = _in_plane_refit(b, a, spun, mb, *args)
    assert refit is not None and axis_deg(refit.rotation) < 1.0
    assert _in_plane_refit(b, a, true, mb, *args) is None
