"""The command line: fast help, and scene → scan → view on a real (tiny) run."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from houseditto.cli import main
from houseditto.types import ScenePointCloud


def test_help_is_fast_and_lists_the_verbs():
    """Fast by construction (no wall clock here): the CLI imports none of the heavy packages."""
    out = subprocess.run([sys.executable, "-m", "houseditto.cli", "--help"], capture_output=True, text=True,
                         check=True).stdout
    for verb in ("scene", "scan", "view", "run", "eval", "hotspots", "train"):
        assert verb in out
    mods = subprocess.run([sys.executable, "-c", "import houseditto.cli, sys; "
                           "print(sorted(m for m in ('torch','pybullet','numpy','scipy') if m in sys.modules))"],
                          capture_output=True, text=True, check=True).stdout.strip()
    assert mods == "[]"


def test_scene_scan_view_round_trip(tmp_path, capsys):
    scene_dir = tmp_path / "scene"
    assert main(["scene", "--category", "nightstand", "--seed", "3", "--out", str(scene_dir)]) == 0
    doc = json.loads((scene_dir / "scene.json").read_text())
    assert doc["format_version"] == 1 and [o["category"] for o in doc["objects"]] == ["structure", "nightstand"]
    scan = tmp_path / "scan.npz"
    assert main(["--quiet", "scan", str(scene_dir), "--out", str(scan), "--width", "160", "--height", "120"]) == 0
    cloud = ScenePointCloud.load(scan)
    assert len(cloud) > 1000 and cloud.truth is not None
    assert set(np.unique(cloud.truth.part_index)) == {-1, 0, 1}  # floor/carcass, drawer, door all seen
    assert main(["--quiet", "view", str(scan)]) == 0
    page = (tmp_path / "scan.html").read_text()
    assert "nightstand_0/drawer_1_joint" in page and "https://" not in page
    from houseditto.scan_io import write_ply

    write_ply(tmp_path / "scan.ply", cloud.xyz, cloud.rgb)  # a user's PLY: the cloud alone, no truth
    assert main(["--quiet", "view", str(tmp_path / "scan.ply")]) == 0
    assert f"{len(cloud):,}" in (tmp_path / "scan.html").read_text()
    (tmp_path / "scan.txt").write_text("1 2 3\n")
    assert main(["--quiet", "view", str(tmp_path / "scan.txt")]) == 2
    assert "scan.txt" in capsys.readouterr().err
    assert main(["--quiet", "view", str(tmp_path / "scan.ply"), "--png", str(tmp_path / "x.png")]) == 2
    assert "--png needs an output folder" in capsys.readouterr().err and not (tmp_path / "x.png").exists()


def test_apartment_scene_from_a_split(tmp_path):
    assert main(["--quiet", "scene", "--split", "val", "--seed", "2", "--rooms", "2", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "scene.json").read_text())
    assert doc["meta"]["seed"] == 1_000_002 and len(doc["meta"]["rooms"]) == 2


def test_quiet_after_the_verb_version_presets_and_bad_values(tmp_path, capsys):
    import pytest

    from houseditto.cli import build_parser

    args = build_parser("run").parse_args(["run", "--quiet", "--preset", "fast-test"])
    assert args.quiet and args.preset == "fast-test"
    assert build_parser("run").parse_args(["--quiet", "run"]).quiet
    assert not build_parser("run").parse_args(["run"]).quiet
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and "houseditto 0." in capsys.readouterr().out
    assert build_parser("run").parse_args(["run", "--noise"]).noise == "default"
    assert build_parser("eval").parse_args(["eval", "--noise", "depth-5mm"]).noise == "depth-5mm"
    assert build_parser("eval").parse_args(["eval"]).noise is None
    bads = (["run", "--preset", "nope"], ["run", "--max-hotspots", "x"], ["scan", "s", "--out", "o", "--voxel", "a"],
            ["eval", "--noise", "5mm"])
    for bad in bads:
        with pytest.raises(SystemExit) as e:
            main(bad)
        assert e.value.code == 2 and "error:" in capsys.readouterr().err


def test_flags_and_help_come_from_the_config_dataclasses(capsys):
    """Defaults are the dataclasses' own: help shows them, and an untouched flag leaves the config alone."""
    from houseditto.cli import build_parser
    from houseditto.cli.config_fields import apply
    from houseditto.pipeline.system import PRESETS
    from houseditto.sim.sensing import ScanConfig
    from houseditto.train.affordance import AffordanceTrainConfig

    parser = build_parser(None)  # every verb complete
    args = parser.parse_args(["train", "affordance", "--points", "512", "--data", "a", "b"])
    cfg = apply(AffordanceTrainConfig(), args, ("n_points", "data", "epochs"))
    assert cfg.n_points == 512 and cfg.data == ("a", "b") and cfg.epochs == AffordanceTrainConfig().epochs
    for argv, text in ((["scan", "--help"], f"(default: {ScanConfig().width})"),
                       (["train", "affordance", "--help"], "Points per training block (default: 2048)"),
                       (["run", "--help"], "the shipped verifier.pt")):
        import pytest

        with pytest.raises(SystemExit):
            build_parser(argv[0]).parse_args(argv)
        assert text in " ".join(capsys.readouterr().out.split())
    assert set(PRESETS) >= {"default", "fast-test"}


def test_a_wrong_kind_of_weights_is_one_line_exit_2(tmp_path, capsys):
    from houseditto.weights import packaged

    assert main(["--quiet", "hotspots", str(tmp_path / "x.npz"), "--out", str(tmp_path / "h.json"),
                 "--weights", packaged("verifier.pt")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "expected 'affordance'" in err


def test_outputs_are_checked_before_compute_and_written_only_on_success(tmp_path, capsys):
    import pytest

    from houseditto.outputs import staged_dir

    a_file = tmp_path / "taken"
    a_file.write_text("keep me")
    for argv in (["--quiet", "run", "--out", str(a_file)], ["--quiet", "run", "--out", str(a_file / "sub")],
                 ["--quiet", "hotspots", str(tmp_path / "missing.npz"), "--out", str(tmp_path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and "\n" not in err and ("file" in err or "folder" in err)
    assert a_file.read_text() == "keep me"
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("the earlier run")
    with pytest.raises(RuntimeError):
        with staged_dir(out) as stage:
            (stage / "report.md").write_text("half a run")
            raise RuntimeError("the run failed")
    assert (out / "report.md").read_text() == "the earlier run" and sorted(p.name for p in tmp_path.iterdir()) == [
        "out", "taken"]
    with staged_dir(out) as stage:
        (stage / "report.md").write_text("the new run")
        (stage / "parts").mkdir()
    assert (out / "report.md").read_text() == "the new run" and (out / "parts").is_dir()


def test_library_messages_go_to_the_houseditto_logger_and_the_cli_shows_them_on_stderr(capsys):
    import logging

    from houseditto.logs import configure, log

    configure(quiet=False)
    log.info("a stage")
    configure(quiet=True)
    log.info("hidden")
    log.warning("a warning")
    err = capsys.readouterr().err
    assert "[houseditto] a stage" in err and "hidden" not in err and "[houseditto] a warning" in err
    assert log is logging.getLogger("houseditto") and sum(type(h).__name__ == "_TqdmHandler" for h in log.handlers) == 1
    configure(quiet=False)
