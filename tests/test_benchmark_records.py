"""benchmarks/generalisation.py's ablation table: equal N, and only records of the current code."""

from __future__ import annotations

import json

from conftest import load_benchmark


def test_the_ablation_table_leaves_out_records_of_other_code_and_names_them(tmp_path):
    gen = load_benchmark("generalisation")
    digest = gen.config_digest(gen.VARIANTS["default"])
    folder = tmp_path / "scenes" / "default"
    folder.mkdir(parents=True)
    for scene, found, stamp in (("s1", 3, digest), ("s2", 1, digest), ("s3", 4, "an older system")):
        (folder / f"{scene}.json").write_text(json.dumps({
            "variant": "default", "scene": scene, "digest": stamp, "true_parts": 4, "found": found,
            "predicted": found, "found_prismatic": 0, "true_prismatic": 0, "found_revolute": found,
            "true_revolute": 4, "axis_deg": {"prismatic": [], "revolute": [0.5] * found}, "tried": 8}))
    text = gen.report(tmp_path, ["default"])
    row = json.loads((tmp_path / "ablation.json").read_text())["table"]["default"]
    assert row["scenes"] == "2" and row["true_parts"] == "8" and row["recall"].startswith("0.50")
    assert "default: s3" in text
