"""Long jobs killed with SIGKILL mid-way resume to the results of a straight run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

COLLECT = """
import sys
from dataclasses import replace
from houseditto.data.collect import collect
from houseditto.data.exploration import CollectConfig
from houseditto.sim.sensing import ObserveConfig, ScanConfig
cfg = replace(CollectConfig(), tries=30, max_parts=2, scan=ScanConfig(width=240, height=180, voxel_m=0.03),
              observe=ObserveConfig(width=240, height=180))
collect(sys.argv[1], "train", [int(s) for s in sys.argv[2:]], cfg, workers=1, progress=False)
"""


def _kill_when(proc: subprocess.Popen, ready, timeout_s: float = 600.0) -> None:
    """SIGKILL ``proc`` as soon as ``ready()`` holds (it must not have finished by itself)."""
    t0 = time.monotonic()
    while not ready():
        assert proc.poll() is None, "the job finished before it could be killed"
        assert time.monotonic() - t0 < timeout_s
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()


def test_a_killed_collection_resumes_to_the_straight_runs_shards(dataset, tmp_path):
    from conftest import TINY
    from houseditto.data.collect import collect

    root, seeds, _ = dataset  # the straight run: the same seeds and config, never interrupted
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", COLLECT, str(killed), *map(str, seeds)],
                            env={**os.environ, "PYTHONPATH": str(Path(__file__).parent)})
    _kill_when(proc, lambda: len(list((killed / "shards").glob("*.json"))) >= 1)
    assert proc.returncode == -signal.SIGKILL and len(list((killed / "shards").glob("*.json"))) < len(seeds)
    collect(killed, "train", seeds, TINY, workers=1, progress=False)  # the same command, rerun
    for s in seeds:
        name = f"scene_{s:07d}.npz"
        with np.load(root / "shards" / name) as a, np.load(killed / "shards" / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                assert np.array_equal(a[k], b[k]), (name, k)
    assert not list(killed.rglob("*.tmp"))  # a half-written file of the killed run is cleared on resume


TRAIN = """
import sys
from test_training import tiny_affordance_config
from houseditto.train.affordance import train_affordance
train_affordance(tiny_affordance_config(sys.argv[1], sys.argv[2]), progress=False)
"""


def test_a_killed_training_resumes_to_the_straight_runs_weights(dataset, tmp_path):
    from houseditto.models.affordance import AffordanceNet
    from houseditto.train.affordance import train_affordance
    from test_training import tiny_affordance_config

    root, _, _ = dataset
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", TRAIN, str(root), str(killed)],
                            env={**os.environ, "PYTHONPATH": str(Path(__file__).parent)})
    _kill_when(proc, lambda: (killed / "last.pt").exists())  # after epoch 1, somewhere in epoch 2
    assert proc.returncode == -signal.SIGKILL
    resumed = train_affordance(tiny_affordance_config(root, killed), progress=False)  # the same command, rerun
    straight = train_affordance(tiny_affordance_config(root, tmp_path / "straight"), progress=False)
    assert [h["epoch"] for h in resumed] == [1, 2] and resumed[1]["train_loss"] == straight[1]["train_loss"]
    a, b = (AffordanceNet.from_checkpoint(d / "last.pt") for d in (killed, tmp_path / "straight"))
    assert all(np.array_equal(x.detach().numpy(), y.detach().numpy()) for x, y in zip(a.parameters(), b.parameters()))


def test_a_killed_run_leaves_no_output_and_its_rerun_matches_a_straight_run(object_scene_factory, tmp_path):
    import golden_files
    from houseditto.cli import main

    scene = object_scene_factory("nightstand", 1)
    argv = ["run", "--scene", str(scene), "--preset", "fast-test", "--max-hotspots", "4"]
    out = tmp_path / "killed"
    cli = "import sys; from houseditto.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", cli, "--quiet", *argv, "--out", str(out)])
    _kill_when(proc, lambda: any(tmp_path.glob(".killed.partial-*/hotspots.json")))  # mid-interaction
    assert not (out / "articulation.json").exists()  # nothing half-written reached --out
    assert main(["--quiet", *argv, "--out", str(out)]) == 0  # the same command, rerun
    assert not list(tmp_path.glob(".killed.partial-*"))  # the killed run's stage is cleared
    assert main(["--quiet", *argv, "--out", str(tmp_path / "straight")]) == 0
    assert golden_files.rounded_outputs(out) == golden_files.rounded_outputs(tmp_path / "straight")


POOL_PARENT = """
import os, time
from houseditto.workers import worker_pool
if __name__ == "__main__":
    pool = worker_pool(1)
    print(pool.submit(os.getpid).result(), flush=True)
    pool.submit(time.sleep, 120)
    time.sleep(120)
"""


def _running(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, dead but not yet reaped, is not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_pool_workers_end_when_their_parent_is_killed(tmp_path):
    """A worker busy with a job does not outlive its SIGKILLed parent (it would go on writing results)."""
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc")
    script = tmp_path / "parent.py"
    script.write_text(POOL_PARENT)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    worker = int(proc.stdout.readline())
    assert _running(worker)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    t0 = time.monotonic()
    while _running(worker) and time.monotonic() - t0 < 30:
        time.sleep(0.1)
    assert not _running(worker)
