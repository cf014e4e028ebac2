"""Property-based robustness of every reader: valid files round-trip; random and structured
mutations (truncation, byte flips, header token deletion / duplication / number changes, huge values,
NaN, wrong JSON types, unknown keys) end in a clean ``InputFileError`` or a valid result — never
another exception, never a hang. The default run is deterministic (``derandomize``); the
``robustness`` marker runs each property with 20× the cases, randomly seeded. The number of cases
run is printed in the terminal summary (see ``tests/conftest.py``)."""

from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from houseditto.errors import InputFileError
from houseditto.scan_io import read_cloud_file
from houseditto.scan_io.lzf import LZFError, lzf_decompress
from houseditto.types import PointCloud, PointTruth
from scan_fixtures import packed_rgb, pcd_bytes, ply_bytes, vertex_element

FIXTURE = __import__("pathlib").Path(__file__).parent / "fixtures" / "mesh_cabinet"
DEADLINE_MS = 1500
INTERESTING = ["0", "-1", "1", "2", "-0", "1.5", "1e39", "-1e39", "1e400", "nan", "NaN", "inf", "-inf", "", "x",
               "255", "256", "65536", "2147483648", "4294967296", "9" * 30, "0x10", "1_000", "\u00e9"]


def _suite(n: int, *strategies):
    """The property as two tests: ``n`` deterministic cases by default, ``20 n`` random ones under the
    ``robustness`` marker."""
    common = dict(deadline=DEADLINE_MS, database=None, print_blob=True,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                         HealthCheck.data_too_large])

    def deco(fn):
        fast = settings(max_examples=n, derandomize=True, **common)(given(*strategies)(fn))
        slow = pytest.mark.robustness(settings(max_examples=20 * n, **common)(given(*strategies)(fn)))
        return fast, slow

    return deco


@pytest.fixture(scope="module", autouse=True)
def _quiet_logger():
    """Dropped-point warnings are expected here by the hundred: keep them out of the report."""
    import logging

    log = logging.getLogger("houseditto")
    level = log.level
    log.setLevel(logging.ERROR)
    yield
    log.setLevel(level)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("props")
    shutil.copytree(FIXTURE, d / "scene")
    return d


def _outcome(stats, name: str, fn):
    """Run ``fn``; a clean InputFileError (one line) is counted and returns None; anything else raises."""
    stats["cases"] += 1
    stats["by_test"][name] = stats["by_test"].get(name, 0) + 1
    try:
        return fn()
    except InputFileError as exc:
        stats["clean_errors"] += 1
        assert "\n" not in str(exc) and len(str(exc)) < 2000, str(exc)[:300]
        return None


def _valid_cloud(c):
    assert c.xyz.dtype == np.float32 and c.xyz.ndim == 2 and c.xyz.shape[1] == 3 and len(c) > 0
    assert np.isfinite(c.xyz).all()
    assert c.rgb.dtype == np.float32 and c.rgb.shape == c.xyz.shape
    assert np.isfinite(c.rgb).all() and c.rgb.min() >= 0 and c.rgb.max() <= 1
    json.dumps(c.meta, allow_nan=False)
    if c.truth is not None:
        assert len(c.truth.part_index) == len(c)


# --- mutations ---------------------------------------------------------------------------------------
def _mutate(data: bytes, draw) -> bytes:
    """One random or structured mutation of file bytes ``data``."""
    op = draw(st.sampled_from(["truncate", "flip", "insert", "delete", "token", "line", "value", "repeat"]))
    n = len(data)
    if n == 0:
        return draw(st.binary(min_size=1, max_size=16))
    if op == "truncate":
        return data[:draw(st.integers(0, max(n - 1, 0)))]
    if op == "flip":
        out = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            out[draw(st.integers(0, n - 1))] ^= draw(st.integers(1, 255))
        return bytes(out)
    if op == "insert":
        at = draw(st.integers(0, n))
        return data[:at] + draw(st.binary(min_size=1, max_size=16)) + data[at:]
    if op == "delete":
        at = draw(st.integers(0, n - 1))
        return data[:at] + data[at + draw(st.integers(1, 32)):]
    lines = data.split(b"\n")
    head = next((i for i, ln in enumerate(lines) if ln.strip() in (b"end_header",) or ln.startswith(b"DATA")),
                min(len(lines) - 1, 12))
    i = draw(st.integers(0, head if op != "value" else len(lines) - 1))
    toks = lines[i].split(b" ")
    if op == "repeat":  # a duplicated or deleted line
        lines[i:i + 1] = [] if draw(st.booleans()) else [lines[i], lines[i]]
    elif op == "line":
        j = draw(st.integers(0, len(lines) - 1))
        lines[i], lines[j] = lines[j], lines[i]
    else:  # "token" / "value": delete, duplicate or replace one token
        k = draw(st.integers(0, len(toks) - 1))
        how = draw(st.sampled_from(["delete", "duplicate", "replace", "replace"]))
        if how == "delete":
            del toks[k]
        elif how == "duplicate":
            toks.insert(k, toks[k])
        else:
            toks[k] = draw(st.sampled_from(INTERESTING) | st.integers(-(2 ** 70), 2 ** 70).map(str)).encode()
        lines[i] = b" ".join(toks)
    return b"\n".join(lines)


# --- valid files -------------------------------------------------------------------------------------
coord = st.floats(-1e4, 1e4, allow_nan=False, width=32)


@st.composite
def ply_files(draw):
    n = draw(st.integers(1, 12))
    xyz = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)), np.float64)
    nan_rows = draw(st.lists(st.integers(0, n - 1), max_size=n - 1, unique=True)) if n > 1 else []
    xyz_type = draw(st.sampled_from(["float", "double", "short", "int"]))
    if xyz_type in ("short", "int"):
        xyz, nan_rows = np.clip(np.round(xyz), -30000, 30000), []
    xyz[nan_rows] = np.nan
    rgb_type = draw(st.sampled_from([None, "uchar", "ushort", "float"]))
    top = {"uchar": 255, "ushort": 65535, "float": 1}.get(rgb_type, 1)
    rgb = None
    if rgb_type:
        rgb = np.array(draw(st.lists(st.tuples(*[st.integers(0, top)] * 3), min_size=n, max_size=n)), np.float64)
        rgb = rgb / 7.0 if rgb_type == "float" and draw(st.booleans()) else rgb
    elements = [vertex_element(xyz, rgb, xyz_type, rgb_type or "uchar")]
    if draw(st.booleans()):
        elements.insert(0, ("face", [("list", "uchar", "int", "vertex_indices")],
                            [[[0, 1, 2]] for _ in range(draw(st.integers(0, 3)))]))
    fmt = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"]))
    keep = np.isfinite(xyz).all(1)
    scale = {"uchar": 255.0, "ushort": 65535.0}.get(rgb_type, 1.0)
    return ply_bytes(elements, fmt), xyz[keep], None if rgb is None else rgb[keep] / scale


@st.composite
def pcd_files(draw):
    height = draw(st.integers(1, 3))
    width = draw(st.integers(1, 5))
    n = width * height
    xyz = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)), np.float32)
    if n > 1:
        xyz[draw(st.lists(st.integers(0, n - 1), max_size=n - 1, unique=True))] = np.nan
    size = draw(st.sampled_from([4, 8]))
    fields = [(k, "F", size, xyz[:, i]) for i, k in enumerate("xyz")]
    colour = draw(st.sampled_from([None, "packed", "rgba", "u1", "u2", "f4"]))
    rgb8 = np.array(draw(st.lists(st.tuples(*[st.integers(0, 255)] * 3), min_size=n, max_size=n)))
    expected = None if colour is None else rgb8 / 255.0
    if colour == "packed":
        fields.append(("rgb", "F", 4, packed_rgb(rgb8)))
    elif colour == "rgba":
        fields.append(("rgba", "U", 4, packed_rgb(rgb8).view(np.uint32)))
    elif colour in ("u1", "u2", "f4"):
        vals = {"u1": rgb8, "u2": rgb8 * 257, "f4": rgb8 / 255.0}[colour]
        fields += [(k, colour[0].upper(), int(colour[1]), vals[:, i]) for i, k in enumerate("rgb")]
    if draw(st.booleans()):
        fields.insert(draw(st.integers(0, len(fields))), ("normal", "F", 4, np.ones((n, 3), np.float32)))
    mode = draw(st.sampled_from(["ascii", "binary", "binary_compressed"]))
    vp = draw(st.none() | st.tuples(coord, coord, coord).map(lambda t: (*t, 1.0, 0.0, 0.0, 0.0)))
    data = pcd_bytes(fields, mode, width=width, height=height, viewpoint=vp, literal_only=draw(st.booleans()))
    keep = np.isfinite(xyz).all(1)
    return data, xyz[keep].astype(np.float64), None if expected is None else expected[keep]


def _roundtrip(work, name, data, xyz, rgb):
    p = work / name
    p.write_bytes(data)
    c = read_cloud_file(p)
    _valid_cloud(c)
    np.testing.assert_allclose(c.xyz, xyz, rtol=1e-6, atol=1e-6)
    if rgb is not None:
        np.testing.assert_allclose(c.rgb, rgb, atol=1e-6)


def _fuzz_cloud(work, property_cases, tag, name, data):
    p = work / name
    p.write_bytes(data)
    c = _outcome(property_cases, tag, lambda: read_cloud_file(p))
    if c is not None:
        _valid_cloud(c)


@_suite(60, ply_files())
def prop_ply_valid_files_round_trip(work, property_cases, case):
    property_cases["cases"] += 1
    property_cases["by_test"]["ply valid"] = property_cases["by_test"].get("ply valid", 0) + 1
    _roundtrip(work, "v.ply", *case)


test_ply_valid_files_round_trip, test_ply_valid_files_round_trip_robust = prop_ply_valid_files_round_trip


@_suite(60, pcd_files())
def prop_pcd_valid_files_round_trip(work, property_cases, case):
    property_cases["cases"] += 1
    property_cases["by_test"]["pcd valid"] = property_cases["by_test"].get("pcd valid", 0) + 1
    _roundtrip(work, "v.pcd", *case)


test_pcd_valid_files_round_trip, test_pcd_valid_files_round_trip_robust = prop_pcd_valid_files_round_trip


@_suite(250, ply_files(), st.data())
def prop_ply_mutations(work, property_cases, case, data):
    mutated = _mutate(case[0], data.draw)
    _fuzz_cloud(work, property_cases, "ply mutated", "m.PLY", mutated)


test_ply_mutations, test_ply_mutations_robust = prop_ply_mutations


@_suite(250, pcd_files(), st.data())
def prop_pcd_mutations(work, property_cases, case, data):
    _fuzz_cloud(work, property_cases, "pcd mutated", "m.pcd", _mutate(case[0], data.draw))


test_pcd_mutations, test_pcd_mutations_robust = prop_pcd_mutations


@_suite(40, st.binary(max_size=400))
def prop_arbitrary_bytes_as_scans(work, property_cases, blob):
    for suffix, prefix in ((".ply", b"ply\nformat ascii 1.0\n"), (".pcd", b"FIELDS x y z\n")):
        _fuzz_cloud(work, property_cases, "arbitrary bytes", "b" + suffix, prefix + blob)


test_arbitrary_bytes_as_scans, test_arbitrary_bytes_as_scans_robust = prop_arbitrary_bytes_as_scans


# --- NPZ ---------------------------------------------------------------------------------------------
weird_arrays = st.sampled_from([
    np.zeros((0, 3)), np.full((2, 3), np.nan), np.full((2, 3), 1e39), np.array([["a", "b", "c"]]),
    np.ones((2, 3), bool), np.ones((2, 3), complex), np.ones(3), np.ones((2, 2)), np.array(1), np.array("1"),
    np.array([[1, 2, 3]], np.int64), np.array([[2.0, -1.0, 0.5]]), np.array([[np.inf, 0.0, 0.0]]),
    np.array(['{"a": [1, {"b": NaN}]}']), np.array("[" * 200 + "]" * 200), np.array('{"a": ' + "1" * 60 + "}"),
])


@_suite(120, st.data())
def prop_npz_mutations(work, property_cases, data):
    p = work / "c.npz"
    n = data.draw(st.integers(1, 6))
    xyz = np.arange(n * 3, dtype=np.float32).reshape(n, 3)
    truth = PointTruth(np.zeros(n, np.int32), -np.ones(n, np.int32)) if data.draw(st.booleans()) else None
    PointCloud(xyz, np.zeros_like(xyz), truth, {"k": 1}).save(p)
    if data.draw(st.booleans()):
        p.write_bytes(_mutate(p.read_bytes(), data.draw))
    else:
        arrays = dict(np.load(p))
        key = data.draw(st.sampled_from([*sorted(arrays), "truth_joints_json", "extra"]))
        arrays[key] = data.draw(weird_arrays)
        if data.draw(st.booleans()):
            arrays.pop(data.draw(st.sampled_from(sorted(arrays))))
        np.savez(p, **arrays)
    c = _outcome(property_cases, "npz", lambda: PointCloud.load(p))
    if c is not None:
        _valid_cloud(c)


test_npz_mutations, test_npz_mutations_robust = prop_npz_mutations


# --- scene.json --------------------------------------------------------------------------------------
json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2 ** 80), 2 ** 80) | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([1e308, 1e-320, 0.0, -0.0, 1.0]) | st.text(max_size=12) | st.sampled_from(INTERESTING),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12)
SCENE = {"format_version": 1, "name": "s", "meta": {"a": [1]},
         "objects": [{"urdf": "cabinet.urdf", "position": [0.5, 0, 0], "orientation_xyzw": [0, 0, 0.3, 1],
                      "scale": 1.0, "name": "c", "category": "cabinet", "fixed_base": True}]}


def _json_mutate(doc, draw):
    """Replace, delete or add one value somewhere in ``doc`` (in place)."""
    node = doc
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            break
        k = draw(st.sampled_from(keys))
        child = node[k]
        if isinstance(child, dict | list) and child and draw(st.booleans()):
            node = child
            continue
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if op == "replace":
            node[k] = draw(json_values)
        elif op == "delete":
            del node[k]
        elif isinstance(node, dict):
            node[draw(st.sampled_from(["extra", "Position", "urdf ", "scale"]))] = draw(json_values)
        else:
            node.append(draw(json_values))
        break


def _mutated_json(doc, draw) -> bytes:
    """A copy of ``doc`` with 1–3 values replaced, deleted or added, as bytes; one time in five its
    bytes mutated too."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 3))):
        _json_mutate(doc, draw)
    text = json.dumps(doc).encode()
    return _mutate(text, draw) if draw(st.integers(0, 4)) == 0 else text


def _valid_scene(spec):
    assert spec.objects
    for o in spec.objects:
        assert o.urdf.is_file() and all(math.isfinite(v) for v in o.position)
        assert abs(sum(q * q for q in o.orientation_xyzw) - 1) < 1e-9 and o.scale > 0
        assert isinstance(o.fixed_base, bool) and isinstance(o.name, str) and o.name


@_suite(180, st.data())
def prop_scene_json_mutations(work, property_cases, data):
    from houseditto.assets.scene_spec import load_scene

    p = work / "scene" / "scene.json"
    p.write_bytes(_mutated_json(SCENE, data.draw))
    confine = data.draw(st.booleans())
    spec = _outcome(property_cases, "scene.json", lambda: load_scene(p, confine=confine))
    if spec is not None:
        _valid_scene(spec)


test_scene_json_mutations, test_scene_json_mutations_robust = prop_scene_json_mutations


# --- interactions.json -------------------------------------------------------------------------------
RECORDED = {"format_version": 1, "up": "z", "interactions": [
    {"before": "b.ply", "after": "a.ply", "contact_before": [0.1, 0.0, 0.5], "contact_after": [0.1, -0.2, 0.5],
     "eyes_before": [[1.0, 0.0, 1.0]], "eyes_after": [[1.0, 0.0, 1.0]],
     "contact_path": [[0.1, 0.0, 0.5], [0.12, -0.1, 0.5], [0.1, -0.2, 0.5]]}]}


@_suite(120, st.data())
def prop_interactions_json_mutations(work, property_cases, data):
    from houseditto.pipeline.recorded import load_interactions

    folder = work / "recorded"
    if not (folder / "a.ply").exists():
        folder.mkdir(exist_ok=True)
        xyz = np.random.default_rng(0).uniform(-0.5, 0.5, (40, 3)).astype(np.float32)
        for name in ("a.ply", "b.ply"):
            (folder / name).write_bytes(ply_bytes([vertex_element(xyz)]))
    (folder / "interactions.json").write_bytes(_mutated_json(RECORDED, data.draw))
    loaded = _outcome(property_cases, "interactions.json", lambda: load_interactions(folder))
    for rec in loaded or ():
        _valid_cloud(rec.before.cloud)
        for v in (rec.contact_before, rec.contact_after):
            assert v.shape == (3,) and np.isfinite(v).all()
        for v in (rec.before.eyes, rec.after.eyes, rec.contact_path):
            assert v is None or (v.ndim == 2 and v.shape[1] == 3 and len(v) and np.isfinite(v).all())


test_interactions_json_mutations, test_interactions_json_mutations_robust = prop_interactions_json_mutations


# --- URDF --------------------------------------------------------------------------------------------
_ATTR = re.compile(rb'="([^"]*)"')
URDF_VALUES = [*INTERESTING, "0 0 0", "nan 0 1", "1 1", "-1 2 3", "1e400 0 0", "door", "body", "../x.obj",
               "/etc/hostname", "handle", "revolute", "prismatic", "floating", '1.0" encoding="bogus',
               '1.0" encoding="utf-16', 'x" name="y', "&amp;", "&bogus;", "<"]


@_suite(150, st.data())
def prop_urdf_mutations(work, property_cases, data):
    from houseditto.assets.urdf_model import read_urdf

    text = (FIXTURE / "cabinet.urdf").read_bytes()
    for _ in range(data.draw(st.integers(1, 3))):
        spans = [m.span(1) for m in _ATTR.finditer(text)]
        if spans and data.draw(st.booleans()):
            a, b = data.draw(st.sampled_from(spans))
            value = data.draw(st.sampled_from(URDF_VALUES))
            text = text[:a] + value.encode() + text[b:]
        else:
            text = _mutate(text, data.draw)
    p = work / "scene" / "m.urdf"
    p.write_bytes(text)
    confine = work / "scene" if data.draw(st.booleans()) else None
    desc = _outcome(property_cases, "urdf", lambda: read_urdf(p, confine_to=confine))
    if desc is not None:
        assert desc.links and desc.root in {lk.name for lk in desc.links}
        for j in desc.joints:
            assert abs(np.linalg.norm(j.axis) - 1) < 1e-9 and all(map(math.isfinite, j.origin_xyz + j.origin_rpy))
        for lk in desc.links:
            assert lk.mass_kg is None or (math.isfinite(lk.mass_kg) and lk.mass_kg >= 0)
            assert all(m.is_file() for m in lk.meshes)


test_urdf_mutations, test_urdf_mutations_robust = prop_urdf_mutations


# --- LZF ---------------------------------------------------------------------------------------------
@_suite(100, st.binary(max_size=300), st.integers(0, 2000))
def prop_lzf_never_crashes(property_cases, blob, size):
    property_cases["cases"] += 1
    property_cases["by_test"]["lzf"] = property_cases["by_test"].get("lzf", 0) + 1
    try:
        out = lzf_decompress(blob, size)
    except LZFError:
        property_cases["clean_errors"] += 1
        return
    assert len(out) == size


test_lzf_never_crashes, test_lzf_never_crashes_robust = prop_lzf_never_crashes
