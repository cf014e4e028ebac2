"""benchmarks/noise.py: the table at equal N, and noiseless runs taken from the generalisation records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import load_benchmark


@pytest.fixture(scope="module")
def noise():
    return load_benchmark("noise")


def _record(condition, scene, found, revolute, digest="d"):
    return {"condition": condition, "digest": digest, "scene": f"set/{scene}", "true_parts": 4, "found": found,
            "predicted": found, "true_revolute": 2, "true_prismatic": 2,
            "axis_deg": {"revolute": revolute, "prismatic": [0.5]}, "tried": 10}


def test_the_table_compares_conditions_on_the_scenes_all_of_them_ran(tmp_path, noise):
    """Equal N (a scene only one condition ran is left out), and only records of the current code:
    scene d's depth-5-mm record, made by another system (its digest), is left out and named."""
    records = {"none": [("a", 4, [1.0, 1.0]), ("b", 4, [1.0, 1.0]), ("c", 4, [9.0]), ("d", 4, [1.0])],
               "depth 5 mm": [("a", 3, [2.0, 2.0]), ("b", 3, [2.0]), ("d", 0, [], "an older system")]}
    for condition, rows in records.items():
        folder = tmp_path / "scenes" / noise._slug(condition)
        folder.mkdir(parents=True)
        for scene, found, revolute, *stale in rows:
            digest = stale[0] if stale else noise.digest(condition)
            (folder / f"set__{scene}.json").write_text(json.dumps(_record(condition, scene, found, revolute, digest)))
    noise.report(tmp_path)
    table = json.loads((tmp_path / "noise.json").read_text())
    assert table["scenes"] == ["set__a", "set__b"]  # c ran noiseless only, d's noisy run is stale
    assert "depth 5 mm: set__d" in (tmp_path / "noise.md").read_text()
    none, deep = table["table"]["none"], table["table"]["depth 5 mm"]
    assert none["found"] == 1.0 and deep["found"] == 0.75 and deep["found_vs_noiseless"] == 0.75
    assert none["revolute_mean"] == 1.0 and deep["revolute_vs_noiseless"] == 2.0 and deep["revolute_n"] == 3
    assert (tmp_path / "noise.png").stat().st_size > 0 and "depth 5 mm" in (tmp_path / "noise.md").read_text()


def test_noiseless_runs_come_from_generalisation_records_of_the_same_digest(tmp_path, noise):
    records = tmp_path / "records"
    records.mkdir()
    for scene, digest in (("s1", "same"), ("s2", "other")):
        rec = _record("default", scene, 2, [0.3]) | {"variant": "default", "digest": digest, "scene": scene}
        (records / f"{scene}.json").write_text(json.dumps(rec))
    jobs = [(c, f"/data/set/{s}", str(tmp_path / "out" / f"{noise._slug(c)}__{s}.json"))
            for s in ("s1", "s2", "s3") for c in ("none", "depth 5 mm")]
    (tmp_path / "out").mkdir()
    left = noise.reuse_noiseless(jobs, [str(records)], "same")
    assert [(c, Path(s).name) for c, s, _ in left] == [("depth 5 mm", "s1"), ("none", "s2"), ("depth 5 mm", "s2"),
                                                       ("none", "s3"), ("depth 5 mm", "s3")]
    written = json.loads((tmp_path / "out" / "none__s1.json").read_text())
    assert written["digest"] == "same" and written["scene"] == "set/s1" and written["found"] == 2
    assert written["condition"] == "none" and written["axis_deg"]["revolute"] == [0.3]
