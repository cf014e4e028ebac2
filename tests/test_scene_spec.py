"""scene.json loading: the documented format loads, every kind of bad file gets a one-line error."""

from __future__ import annotations

import json
import shutil

import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.cli import main
from houseditto.errors import InputFileError


def _write(tmp_path, doc, with_urdf=True):
    if with_urdf:
        shutil.copytree(pytest.FIXTURES_MESH, tmp_path / "obj", dirs_exist_ok=True)
    p = tmp_path / "scene.json"
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


@pytest.fixture(autouse=True)
def _fixture_dir(mesh_scene):
    pytest.FIXTURES_MESH = mesh_scene.parent


GOOD = {"format_version": 1, "objects": [{"urdf": "obj/cabinet.urdf", "position": [1, 2, 0],
                                          "orientation_xyzw": [0, 0, 0, 2], "scale": 1.5}]}


def test_minimal_format_loads_with_relative_paths(tmp_path):
    spec = load_scene(_write(tmp_path, GOOD))
    (obj,) = spec.objects
    assert obj.urdf == (tmp_path / "obj" / "cabinet.urdf").resolve()
    assert obj.position == (1.0, 2.0, 0.0)
    assert obj.orientation_xyzw == (0.0, 0.0, 0.0, 1.0)  # normalised
    assert obj.scale == 1.5 and obj.fixed_base and obj.category == "unknown"


def test_folder_holding_scene_json_loads(tmp_path):
    _write(tmp_path, GOOD)
    assert len(load_scene(tmp_path).objects) == 1


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d["objects"][0].update(urdf="missing.urdf"), "not found"),
        (lambda d: d.update(colour="red"), "unknown top-level key"),
        (lambda d: d["objects"][0].update(pose=[0, 0, 0]), "unknown key"),
        (lambda d: d["objects"][0].update(position=[0, float("nan"), 0]), "NaN"),
        (lambda d: d["objects"][0].update(position=[0, 0]), "list of 3 numbers"),
        (lambda d: d["objects"][0].update(orientation_xyzw=[0, 0, 0, 0]), "zero quaternion"),
        (lambda d: d["objects"][0].update(scale=-1), "positive number"),
        (lambda d: d.update(format_version=7), "format_version"),
        (lambda d: d.update(objects=[]), "non-empty list"),
    ],
)
def test_bad_scene_files_get_clear_errors(tmp_path, mutate, message):
    doc = json.loads(json.dumps(GOOD))
    mutate(doc)
    text = json.dumps(doc).replace("NaN", "NaN")
    p = _write(tmp_path, text)
    with pytest.raises(InputFileError) as err:
        load_scene(p)
    assert message in str(err.value)
    assert str(p) in str(err.value)
    assert "\n" not in str(err.value)


def test_invalid_json_names_line_and_column(tmp_path):
    p = _write(tmp_path, '{"format_version": 1,\n "objects": [}')
    with pytest.raises(InputFileError, match=r"not valid JSON .*line 2"):
        load_scene(p)


def test_cli_reports_bad_scene_in_one_line(tmp_path, capsys):
    p = _write(tmp_path, {"format_version": 1, "objects": [{"urdf": "nope.urdf", "position": [0, 0, 0]}]})
    assert main(["scan", str(p), "--out", str(tmp_path / "scan.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "nope.urdf" in err and "\n" not in err
    assert not (tmp_path / "scan.npz").exists()
