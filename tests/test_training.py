"""Training runs for real on a tiny dataset, checkpoints, resumes, and reloads for inference."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from houseditto.models.affordance import AffordanceNet, AffordanceNetConfig
from houseditto.models.articulation import ArticulationNet, ArticulationNetConfig
from houseditto.train.affordance import AffordanceTrainConfig, train_affordance
from houseditto.train.articulation import ArticulationTrainConfig, train_articulation

TINY_AFF = AffordanceNetConfig(levels=((64, (0.1,), (8,), ((16, 16),)), (16, (0.4,), (8,), ((32, 32),))),
                               fp_widths=((32,), (16,)), head_width=16)
TINY_ART = ArticulationNetConfig(levels=((64, (0.1,), (8,), ((16, 16),)), (16, (0.4,), (8,), ((32, 32),))),
                                 fp_widths=((32,), (32,)), attention_heads=2, head_width=16)


def tiny_affordance_config(root, out) -> AffordanceTrainConfig:
    """Two epochs of the tiny affordance net on the tiny dataset at ``root``, into ``out``, on one torch
    thread (as every command computes, ``houseditto.threads``): a run in a fresh process and one in this
    test process, whose thread count earlier tests' commands set, then add in the same order."""
    return AffordanceTrainConfig(data=(str(root),), val=(str(root),), out=str(out), epochs=2, batch_size=4,
                                 n_points=256, blocks_per_scene=4, val_blocks_per_scene=2, val_scenes_for_hotspots=1,
                                 net=TINY_AFF, threads=1)


def test_affordance_training_resumes_and_reloads(dataset, tmp_path):
    root, _, _ = dataset
    cfg = tiny_affordance_config(root, tmp_path / "run")
    # stopped after its first epoch (as a killed run is), then rerun with the same command
    first = train_affordance(replace(cfg, max_minutes=1e-9), progress=False)
    assert [h["epoch"] for h in first] == [1]
    resumed = train_affordance(cfg, progress=False)
    assert [h["epoch"] for h in resumed] == [1, 2]
    assert json.loads((tmp_path / "run" / "history.json").read_text())[-1]["epoch"] == 2
    assert (tmp_path / "run" / "history.png").read_bytes()[:4] == b"\x89PNG"  # the curves, drawn each epoch
    # resuming is training on: the same second epoch and the same weights as two epochs in one go
    straight = train_affordance(replace(cfg, out=str(tmp_path / "straight")), progress=False)
    assert straight[1]["train_loss"] == resumed[1]["train_loss"]
    a, b = (AffordanceNet.from_checkpoint(tmp_path / d / "last.pt") for d in ("run", "straight"))
    assert all(np.array_equal(x.detach().numpy(), y.detach().numpy()) for x, y in zip(a.parameters(), b.parameters()))
    assert 0.0 <= resumed[-1]["val_ap"] <= 1.0 and np.isfinite(resumed[-1]["train_loss"])


def test_articulation_training_runs_and_validates(dataset, tmp_path):
    root, _, _ = dataset
    cfg = ArticulationTrainConfig(data=(str(root),), val=(str(root),), out=str(tmp_path / "art"), epochs=1,
                                  batch_size=2, n_points=256, val_samples=2, net=TINY_ART)
    (h,) = train_articulation(cfg, progress=False)
    assert np.isfinite(h["train_loss"]) and 0.0 <= h["net_iou"] <= 1.0
    assert h["net_n"] == 2 and np.isfinite(h["net_type_acc"])
    model = ArticulationNet.from_checkpoint(tmp_path / "art" / "best.pt")
    assert model.cfg.variant == "full"


def test_shipped_checkpoints_are_half_precision_checksummed_and_resumable(dataset, tmp_path):
    import torch

    from houseditto.train.checkpoint import ship_checkpoint
    from houseditto.train.loop import resume
    from houseditto.weights import load_checkpoint, write_sha256sums

    root, _, _ = dataset
    cfg = ArticulationTrainConfig(data=(str(root),), val=(str(root),), out=str(tmp_path / "art"), epochs=1,
                                  batch_size=2, n_points=256, val_samples=1, net=TINY_ART)
    train_articulation(cfg, progress=False)
    ship = tmp_path / "weights"
    ship.mkdir()
    ship_checkpoint(tmp_path / "art" / "best.pt", ship / "a.pt")
    ship_checkpoint(tmp_path / "art" / "last.pt", ship / "a_last.pt", resumable=True)
    write_sha256sums(ship)
    assert all(v.dtype == torch.float16 for v in load_checkpoint(ship / "a.pt")["model"].values()
               if v.is_floating_point())
    full = ArticulationNet.from_checkpoint(tmp_path / "art" / "best.pt")
    half = ArticulationNet.from_checkpoint(ship / "a.pt")
    x, c = torch.rand(1, 256, 6), torch.zeros(1, 3)
    with torch.no_grad():
        assert torch.allclose(full(x, x, c, c)["seg_before"], half(x, x, c, c)["seg_before"], atol=2e-2)
    run = tmp_path / "again"
    run.mkdir()
    (run / "last.pt").write_bytes((ship / "a_last.pt").read_bytes())
    model = type(full)(full.cfg)
    opt = torch.optim.AdamW(model.parameters())
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=2)
    history, epoch = resume(run, model, opt, sched)
    assert epoch == 1 and len(history) == 1
