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


# --- strict JSON: types, limits, unknown keys -------------------------------------------------------
@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d["objects"][0].update(scale=True), "scale must be a number, got a boolean"),
        (lambda d: d["objects"][0].update(position=["1", 0, 0]), r"position\[0\] must be a number, got a string"),
        (lambda d: d["objects"][0].update(position=[True, 0, 0]), "got a boolean"),
        (lambda d: d["objects"][0].update(urdf=7), "urdf must be a string, got an integer"),
        (lambda d: d["objects"][0].update(urdf=["a"]), "urdf must be a string"),
        (lambda d: d["objects"][0].update(urdf="x" * 100_000), "characters long"),
        (lambda d: d["objects"][0].update(fixed_base=1), "true or false"),
        (lambda d: d["objects"][0].update(name=""), "non-empty"),
        (lambda d: d["objects"][0].update(category=3), "category must be a string"),
        (lambda d: d["objects"][0].update(orientation_xyzw=[1e300, 1e300, 0, 0]), None),  # normalisable
        (lambda d: d.update(format_version=True), "format_version"),
        (lambda d: d.update(format_version=1.0), "format_version"),
        (lambda d: d.update(objects={"a": 1}), "must be a list"),
        (lambda d: d.update(objects=[3]), r"objects\[0\] must be a JSON object"),
        (lambda d: d.update(name=5), "name must be a string"),
    ],
)
def test_scene_values_are_strictly_typed(tmp_path, mutate, message):
    doc = json.loads(json.dumps(GOOD))
    mutate(doc)
    p = _write(tmp_path, doc)
    if message is None:
        spec = load_scene(p)
        assert abs(sum(q * q for q in spec.objects[0].orientation_xyzw) - 1.0) < 1e-12
        return
    with pytest.raises(InputFileError, match=message) as err:
        load_scene(p)
    assert len(str(err.value)) < 600 and "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"format_version": 1, "objects": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested deeper"),
        ('{"format_version": 1, "objects": [{"urdf": "obj/cabinet.urdf", "position": [' + "9" * 5000 + ", 0, 0]}]}",
         "digits"),
        ('{"format_version": 1, "objects": [{"urdf": "obj/cabinet.urdf", "position": [1e400, 0, 0]}]}',
         "NaN or infinite"),
        ('{"format_version": 1, "objects": [{"urdf": "obj/cabinet.urdf", "position": [0, 0, 0], "scale": 1e400}]}',
         "NaN or infinite"),
        ('{"format_version": 1, "objects": [{"urdf": "obj/cabinet.urdf", "position": [0, 0, 0], '
         '"orientation_xyzw": [1e308, 1e308, 1e308, 1e308]}]}', None),
        (b'\xff\xfe{"format_version": 1}', "not UTF-8"),
        ("[1, 2]", "must hold a JSON object"),
    ],
)
def test_hostile_json_gets_clean_errors(tmp_path, text, message):
    shutil.copytree(pytest.FIXTURES_MESH, tmp_path / "obj", dirs_exist_ok=True)
    p = tmp_path / "scene.json"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    if message is None:
        assert load_scene(p).objects[0].orientation_xyzw == pytest.approx((0.5, 0.5, 0.5, 0.5))
        return
    with pytest.raises(InputFileError, match=message):
        load_scene(p)


def test_absurd_scene_paths_get_clean_errors(tmp_path):
    for bad in ("s" * 100_000, str(tmp_path / "a\0b"), 3):
        with pytest.raises(InputFileError):
            load_scene(bad)


# --- URDF validation ---------------------------------------------------------------------------------
URDF = """<?xml version="1.0"?>
<robot name="box">
  <link name="base"><inertial><mass value="{base_mass}"/></inertial>
    <visual><origin xyz="{origin}"/><geometry><box size="{size}"/></geometry>
      <material name="m"><color rgba="{rgba}"/></material></visual>
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision></link>
  <link name="door"><inertial><mass value="{mass}"/></inertial></link>
  <joint name="hinge" type="{jtype}"><parent link="base"/><child link="{child}"/>
    <origin xyz="0 0 0"/><axis xyz="{axis}"/><limit lower="{lower}" upper="1.5" effort="1" velocity="1"/></joint>
</robot>
"""
URDF_OK = dict(base_mass="0", origin="0 0 0.5", size="1 1 1", rgba="0.5 0.5 0.5 1", mesh="m.obj", mass="2",
               jtype="revolute", child="door", axis="0 0 1", lower="0")


def _urdf_scene(tmp_path, confine_mesh=None, **changes):
    from houseditto.assets.urdf_model import read_urdf

    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    fields = dict(URDF_OK, **changes)
    (tmp_path / "box.urdf").write_text(URDF.format(**fields))
    p = _write(tmp_path, {"format_version": 1, "objects": [{"urdf": "box.urdf", "position": [0, 0, 0]}]},
               with_urdf=False)
    return p, lambda: read_urdf(tmp_path / "box.urdf", confine_to=confine_mesh)


def test_valid_urdf_reads_its_tree(tmp_path):
    p, read = _urdf_scene(tmp_path, axis="0 0 2")
    desc = read()
    assert desc.root == "base" and [j.name for j in desc.joints] == ["hinge"]
    assert desc.joints[0].axis == (0.0, 0.0, 1.0) and desc.joints[0].upper == 1.5
    assert desc.meshes == (tmp_path / "m.obj",)
    assert load_scene(p, confine=True).objects[0].urdf == (tmp_path / "box.urdf").resolve()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (dict(axis="0 0 0"), "axis '0 0 0' is a zero vector"),
        (dict(axis="nan 0 1"), "NaN or infinite"),
        (dict(axis="0 1"), "must be 3 number"),
        (dict(origin="nan 0 0"), "NaN or infinite"),
        (dict(origin="0 0 1e400"), "NaN or infinite"),
        (dict(mass="-1"), "must be ≥ 0"),
        (dict(mass="0"), "mass must be positive"),
        (dict(size="1 0 1"), "must be positive"),
        (dict(size="1 -1 1"), "must be positive"),
        (dict(rgba="2 0 0 1"), r"must lie in \[0, 1\]"),
        (dict(jtype="hinge"), "unknown joint type"),
        (dict(child="nowhere"), "is not a link"),
        (dict(child="base"), "one tree|child of two|cycle"),
        (dict(lower="2"), "lower 2 > upper 1.5"),
        (dict(mesh="missing.obj"), "not found"),
        (dict(mesh=""), "empty path"),
    ],
)
def test_bad_urdfs_get_clear_errors(tmp_path, changes, message):
    p, read = _urdf_scene(tmp_path, **changes)
    for load in (read, lambda: load_scene(p)):
        with pytest.raises(InputFileError, match=message) as err:
            load()
        assert str(err.value).startswith(str(tmp_path / "box.urdf")) and "\n" not in str(err.value)


@pytest.mark.parametrize("text", ["<robot", "<?xml version='1.0'?><!DOCTYPE r [<!ENTITY a 'b'>]><robot name='r'/>",
                                  "<robots name='r'/>", "<robot name='r'></robot>", "\xff\xfe"])
def test_broken_urdf_xml_gets_clear_errors(tmp_path, text):
    from houseditto.assets.urdf_model import read_urdf

    (tmp_path / "r.urdf").write_text(text, errors="surrogateescape")
    with pytest.raises(InputFileError):
        read_urdf(tmp_path / "r.urdf")


def test_confine_refuses_paths_that_leave_the_scene_folder(tmp_path):
    scene = tmp_path / "scene"
    shutil.copytree(pytest.FIXTURES_MESH, tmp_path / "outside")
    scene.mkdir()
    for urdf, message in ((str(tmp_path / "outside" / "cabinet.urdf"), "absolute path"),
                          ("../outside/cabinet.urdf", "leaves the scene folder")):
        p = _write(scene, {"format_version": 1, "objects": [{"urdf": urdf, "position": [0, 0, 0]}]}, with_urdf=False)
        assert len(load_scene(p).objects) == 1  # allowed by default
        with pytest.raises(InputFileError, match=message):
            load_scene(p, confine=True)
    # a URDF inside the folder whose meshes lie outside it
    text = (tmp_path / "outside" / "cabinet.urdf").read_text().replace('filename="', 'filename="../outside/')
    (scene / "cabinet.urdf").write_text(text)
    p = _write(scene, {"format_version": 1, "objects": [{"urdf": "cabinet.urdf", "position": [0, 0, 0]}]},
               with_urdf=False)
    assert len(load_scene(p).objects) == 1
    with pytest.raises(InputFileError, match=r"cabinet\.urdf: .*mesh path .* leaves the scene folder"):
        load_scene(p, confine=True)


# --- the strict validators the integrator uses for interactions.json ---------------------------------
def test_strict_validators():
    import numpy as np

    from houseditto import io_utils as v

    rec = {"before": "a.ply", "contact_before": [1, 2.5, 3], "eyes_before": [[0, 0, 1]]}
    assert v.require_keys(rec, "f.json", required=["before", "contact_before"], optional=["eyes_before"],
                          where="interaction 3") is rec
    with pytest.raises(InputFileError, match=r"f\.json: interaction 3: unknown key\(s\) \['contact_befor'\]"):
        v.require_keys({"contact_befor": 1, "before": 1, "contact_before": 1}, "f.json",
                       required=["before", "contact_before"], where="interaction 3")
    with pytest.raises(InputFileError, match=r"interaction 3: missing required key\(s\) \['before'\]"):
        v.require_keys({}, "f.json", required=["before"], where="interaction 3")
    np.testing.assert_array_equal(v.as_vec3(rec["contact_before"], "f.json", "c"), [1, 2.5, 3])
    assert v.as_points(rec["eyes_before"], "f.json", "eyes").shape == (1, 3)
    assert np.allclose(v.as_unit_vector([0, 3, 4], "f", "axis"), [0, 0.6, 0.8])
    for bad in ([1, 2], [1, 2, "3"], [1, 2, True], [1, 2, float("nan")], "1 2 3", None, [1, 2, 10**400]):
        with pytest.raises(InputFileError, match=r"^f\.json: c"):
            v.as_vec3(bad, "f.json", "c")
    with pytest.raises(InputFileError, match="zero axis"):
        v.as_unit_vector([0, 0, 0], "f", "axis", name="axis")
    assert v.as_finite_float(3, "f", "x", positive=True) == 3.0
    for bad, kw in ((0, {"positive": True}), (-1, {"minimum": 0}), (True, {}), ("2", {})):
        with pytest.raises(InputFileError):
            v.as_finite_float(bad, "f", "x", **kw)
    assert v.as_str("y", "f", "up", choices=("z", "y")) == "y"
    with pytest.raises(InputFileError, match="one of"):
        v.as_str("x", "f", "up", choices=("z", "y"))
    with pytest.raises(InputFileError, match="must be an integer"):
        v.as_int(1.0, "f", "n")


def test_lone_urdf_is_a_scene_standing_on_a_floor(tmp_path):
    from houseditto.sim.world import PyBulletWorld

    shutil.copytree(pytest.FIXTURES_MESH, tmp_path / "obj")
    urdf = tmp_path / "obj" / "cabinet.urdf"
    spec = load_scene(urdf, confine=True)
    (obj,) = spec.objects
    assert obj.urdf == urdf.resolve() and obj.name == "cabinet_0" and obj.fixed_base
    assert obj.position[:2] == (0.0, 0.0) and obj.position[2] == spec.meta["lone_urdf_lift_m"]
    with PyBulletWorld(spec) as world:
        assert len(world.bodies) == 2 and len(world.joints) >= 1  # the cabinet and the floor slab
        lo = world.pb.getAABB(world.bodies[0], -1, physicsClientId=world.cid)[0]
        lows = [world.pb.getAABB(world.bodies[0], k, physicsClientId=world.cid)[0][2]
                for k in range(-1, world.pb.getNumJoints(world.bodies[0], physicsClientId=world.cid))]
        assert min(lows) == pytest.approx(0.0, abs=0.005)  # stands on z = 0 (AABB margins aside)
        floor_lo, floor_hi = world.pb.getAABB(world.bodies[1], -1, physicsClientId=world.cid)
        assert floor_hi[2] == pytest.approx(0.0, abs=0.005) and floor_lo[0] < lo[0] - 0.9
        assert world.body_to_object == {world.bodies[0]: 0}  # the slab is no object


def test_bad_lone_urdfs_get_clear_errors(tmp_path):
    with pytest.raises(InputFileError, match="no such URDF file"):
        load_scene(tmp_path / "nothing.URDF")
    (tmp_path / "r.urdf").write_text("<robot")
    with pytest.raises(InputFileError) as err:
        load_scene(tmp_path / "r.urdf")
    assert str(err.value).startswith(str(tmp_path / "r.urdf")) and "\n" not in str(err.value)
    for bad, problem in ((-1, "must be ≥ 0"), (1e3, "must be ≤ 100"), (True, "must be a number"),
                         ("1", "must be a number")):
        with pytest.raises(InputFileError, match=f"meta.floor_slab_margin_m {problem}"):
            load_scene(_write(tmp_path, {**GOOD, "meta": {"floor_slab_margin_m": bad}}))
