"""benchmarks/geometry_speed.py's own parts: its noisy looks, its recorded-cabinet column and its SciPy trees."""

from __future__ import annotations

import numpy as np

from conftest import load_benchmark
from houseditto.assets.scene_spec import load_scene
from houseditto.sim.oracle import part_front_normal
from houseditto.sim.sensing import ObserveConfig
from houseditto.sim.world import PyBulletWorld


def test_looks_go_through_the_sensor_model_inside_the_block_and_are_exact_after(object_scene_factory):
    import houseditto.data.exploration as exploration

    speed = load_benchmark("geometry_speed")
    shipped = exploration.observe_object
    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 0))) as world:
        joint = world.joints[0]
        look = (world, joint.part_centre, part_front_normal(world, joint), ObserveConfig())
        exact = shipped(*look).cloud.xyz
        with speed._looks_through("depth-5mm"):
            first, second = (exploration.observe_object(*look).cloud.xyz for _ in range(2))
        assert exploration.observe_object is shipped
        again = exploration.observe_object(*look).cloud.xyz
    assert np.array_equal(again, exact)
    assert not np.array_equal(first, exact) and not np.array_equal(first, second)  # a fresh seed per look


def test_the_shipped_estimator_reads_the_recorded_cabinets_three_parts_within_a_degree():
    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.articulation import ArticulationEstimator
    from houseditto.pipeline.geometric import GeometryConfig
    from houseditto.weights import packaged

    speed = load_benchmark("geometry_speed")
    net = ArticulationNet.from_checkpoint(packaged("articulation_full.pt"))
    errors = speed.recorded_axis_errors(ArticulationEstimator(net, 1024, GeometryConfig()))
    assert len(errors) == 3 and max(errors) < 1.0, errors


def test_every_scipy_tree_gives_the_shipped_estimate_of_a_noisy_recorded_pull():
    """pykdtree's nearest neighbours against SciPy's two layouts, through the whole estimator on the
    recorded cabinet's first pull (a person's, on a noisy scan): the same axis, pivot and segmentation
    to the last bit, and ``nn_tree`` back as shipped after each block."""
    import houseditto.geometry as geometry
    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.articulation import ArticulationEstimator
    from houseditto.pipeline.geometric import GeometryConfig
    from houseditto.weights import packaged

    speed = load_benchmark("geometry_speed")
    net = ArticulationNet.from_checkpoint(packaged("articulation_full.pt"))
    estimator = ArticulationEstimator(net, 1024, GeometryConfig())
    rec = speed._recorded()[0][0]
    shipped_tree, shipped = geometry.nn_tree, estimator.estimate(rec, rec.contact_before)
    for builder in speed.SCIPY_TREES.values():
        with speed._nn_tree_from(builder):
            assert geometry.nn_tree is not shipped_tree
            est = estimator.estimate(rec, rec.contact_before)
        assert geometry.nn_tree is shipped_tree
        for field in ("axis", "pivot", "mobile_before", "mobile_after"):
            assert np.array_equal(getattr(est, field), getattr(shipped, field)), (builder, field)
