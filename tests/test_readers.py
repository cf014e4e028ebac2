"""Scan readers on the files real tools write: big-endian PLY, PLY whose vertex element is not first,
PCL's binary_compressed PCD, organised clouds with NaN points, VIEWPOINT, colours by declared type;
and the bad inputs an outside fuzz campaign found, each with a one-line InputFileError."""

from __future__ import annotations

import logging
import zipfile

import numpy as np
import pytest

from houseditto.errors import InputFileError
from houseditto.scan_io import read_cloud_file, read_pcd, read_ply
from houseditto.scan_io.lzf import LZFError, lzf_decompress
from houseditto.types import PointCloud
from scan_fixtures import lzf_compress, packed_rgb, pcd_bytes, ply_bytes, vertex_element

XYZ = np.array([[0.5, -1.0, 2.0], [1.25, 0.0, -3.5], [4.0, 2.0, 1.0]])
RGB8 = np.array([[255, 0, 10], [0, 128, 255], [51, 102, 153]])


def _write(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


def _error(path, match: str) -> str:
    with pytest.raises(InputFileError, match=match) as err:
        read_cloud_file(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    return msg


# --- PLY --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_every_format_reads_the_same_points_and_colours(tmp_path, fmt):
    p = _write(tmp_path, "s.ply", ply_bytes([vertex_element(XYZ, RGB8)], fmt))
    c = read_cloud_file(p)
    np.testing.assert_allclose(c.xyz, XYZ, atol=1e-6)
    np.testing.assert_allclose(c.rgb, RGB8 / 255.0, atol=1e-6)
    assert c.meta["source"] == str(p) and "dropped_nonfinite" not in c.meta


def test_big_endian_ply_with_double_coordinates(tmp_path):
    p = _write(tmp_path, "be.ply", ply_bytes([vertex_element(XYZ, xyz_type="double")], "binary_big_endian"))
    xyz, rgb = read_ply(p)
    np.testing.assert_array_equal(xyz, XYZ)
    assert rgb is None
    assert np.allclose(read_cloud_file(p).rgb, 0.5)  # no colour: grey


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_whose_vertex_element_is_not_first(tmp_path, fmt):
    camera = ("camera", [("float", "view_px"), ("float", "view_py"), ("uchar", "id")], [[0.5, 1.5, 7]])
    faces = ("face", [("list", "uchar", "int", "vertex_indices")], [[[0, 1, 2]], [[2, 1]], [[0, 1, 2, 0]]])
    p = _write(tmp_path, "o.ply", ply_bytes([camera, faces, vertex_element(XYZ, RGB8), faces], fmt))
    c = read_cloud_file(p)
    np.testing.assert_allclose(c.xyz, XYZ, atol=1e-6)
    np.testing.assert_allclose(c.rgb, RGB8 / 255.0, atol=1e-6)


def test_capital_suffixes_are_accepted(tmp_path):
    a = read_cloud_file(_write(tmp_path, "scan.PLY", ply_bytes([vertex_element(XYZ)])))
    b = read_cloud_file(_write(tmp_path, "scan.Pcd", pcd_bytes([(k, "F", 4, XYZ[:, i]) for i, k in enumerate("xyz")])))
    PointCloud(XYZ, np.zeros_like(XYZ)).save(tmp_path / "scan.NPZ")
    c = read_cloud_file(tmp_path / "scan.NPZ")
    for cloud in (a, b, c):
        np.testing.assert_allclose(cloud.xyz, XYZ, atol=1e-6)


# --- colour by declared type -------------------------------------------------------------------------
@pytest.mark.parametrize(("rgb_type", "values", "expected"), [
    ("uchar", [[255, 0, 51]], [[1.0, 0.0, 0.2]]),
    ("ushort", [[65535, 0, 255]], [[1.0, 0.0, 255 / 65535]]),  # 16-bit: not divided by 255
    ("float", [[0.25, 1.0, 0.0]], [[0.25, 1.0, 0.0]]),
    ("double", [[0.5, 0.5, 0.125]], [[0.5, 0.5, 0.125]]),
])
def test_ply_colour_scaled_by_declared_type(tmp_path, rgb_type, values, expected):
    for fmt in ("ascii", "binary_little_endian"):
        p = _write(tmp_path, f"{fmt}.ply", ply_bytes([vertex_element(XYZ[:1], values, rgb_type=rgb_type)], fmt))
        np.testing.assert_allclose(read_cloud_file(p).rgb, expected, atol=1e-7)


@pytest.mark.parametrize(("rgb_type", "values", "match"), [
    ("uchar", [[300, 0, 0]], "outside the range of its type"),  # ascii only: 300 does not fit a uchar
    ("float", [[1.5, 0, 0]], r"out of range \(float colours must lie in \[0, 1\]\)"),
    ("float", [[-0.1, 0, 0]], "out of range"),
    ("float", [[float("nan"), 0, 0]], "colour holds NaN"),
    ("uchar", [[12.5, 0, 0]], "non-integer"),
    ("int", [[1, 2, 3]], "colours must be uchar"),
])
def test_bad_ascii_ply_colours_are_refused(tmp_path, rgb_type, values, match):
    elem = ("vertex", [("float", "x"), ("float", "y"), ("float", "z"), (rgb_type, "red"), (rgb_type, "green"),
                       (rgb_type, "blue")], [[0.0, 0.0, 0.0, *values[0]]])
    _error(_write(tmp_path, "c.ply", ply_bytes([elem], "ascii")), match)


def test_pcd_colour_fields_by_declared_type(tmp_path):
    xyz = [(k, "F", 4, XYZ[:, i]) for i, k in enumerate("xyz")]
    rgba = packed_rgb(RGB8).view(np.uint32) | np.uint32(0xFF000000)
    for mode in ("ascii", "binary", "binary_compressed"):
        packed = read_cloud_file(_write(tmp_path, f"p{mode}.pcd", pcd_bytes([*xyz, ("rgb", "F", 4, packed_rgb(RGB8))],
                                                                           mode)))
        np.testing.assert_allclose(packed.rgb, RGB8 / 255.0, atol=1e-7)
        as_uint = read_cloud_file(_write(tmp_path, f"u{mode}.pcd", pcd_bytes([*xyz, ("rgba", "U", 4, rgba)], mode)))
        np.testing.assert_allclose(as_uint.rgb, RGB8 / 255.0, atol=1e-7)
        sixteen = [(k, "U", 2, RGB8[:, i] * 257) for i, k in enumerate("rgb")]
        u16 = read_cloud_file(_write(tmp_path, f"s{mode}.pcd", pcd_bytes(xyz + sixteen, mode)))
        np.testing.assert_allclose(u16.rgb, RGB8 / 255.0, atol=1e-6)
    bad = [(k, "F", 4, np.full(3, 2.0)) for k in "rgb"]
    _error(_write(tmp_path, "bad.pcd", pcd_bytes(xyz + bad)), "out of range")


# --- PCD ---------------------------------------------------------------------------------------------
def test_lzf_decompressor_on_a_hand_made_stream():
    stream = bytes([2]) + b"abc" + bytes([(4 << 5) | 0, 2])  # "abc", then 6 bytes from 3 back (overlapping)
    assert lzf_decompress(stream, 9) == b"abcabcabc"
    with pytest.raises(LZFError):
        lzf_decompress(stream, 8)
    with pytest.raises(LZFError, match="before the start"):
        lzf_decompress(bytes([(1 << 5) | 0, 9]), 3)
    data = bytes(range(50)) * 40 + b"\x00" * 3000
    for literal_only in (True, False):
        assert lzf_decompress(lzf_compress(data, literal_only), len(data)) == data
    assert len(lzf_compress(data)) < len(data) // 4


@pytest.mark.parametrize("literal_only", [True, False])
def test_binary_compressed_pcd_column_wise(tmp_path, literal_only):
    rng = np.random.default_rng(0)
    xyz = np.round(rng.uniform(-2, 2, (500, 3)), 2).astype(np.float32)
    rgb = rng.integers(0, 256, (500, 3))
    fields = [(k, "F", 4, xyz[:, i]) for i, k in enumerate("xyz")]
    fields += [("normal", "F", 4, np.zeros((500, 3), np.float32)), ("rgb", "F", 4, packed_rgb(rgb))]
    p = _write(tmp_path, "c.pcd", pcd_bytes(fields, "binary_compressed", literal_only=literal_only))
    c = read_cloud_file(p)
    np.testing.assert_array_equal(c.xyz, xyz)
    np.testing.assert_allclose(c.rgb, rgb / 255.0, atol=1e-7)
    data = bytearray(p.read_bytes())
    data[-1] = 255  # last byte is a literal; a back-reference's offset byte when compressed
    _write(tmp_path, "bad.pcd", bytes(data[:-40]))
    _error(tmp_path / "bad.pcd", "truncated|corrupt binary_compressed")


def test_nan_points_are_dropped_with_a_count(tmp_path, caplog):
    xyz = np.array([[0, 0, 1], [np.nan, np.nan, np.nan], [1, 2, 3], [np.inf, 0, 0]], np.float32)
    rgb = np.array([[255, 0, 0], [0, 0, 0], [0, 255, 0], [0, 0, 255]])
    fields = [(k, "F", 4, xyz[:, i]) for i, k in enumerate("xyz")] + [("rgb", "F", 4, packed_rgb(rgb))]
    for mode in ("ascii", "binary", "binary_compressed"):
        p = _write(tmp_path, f"o{mode}.pcd", pcd_bytes(fields, mode, width=2, height=2))
        with caplog.at_level(logging.WARNING, logger="houseditto"):
            c = read_cloud_file(p)
        assert c.meta["dropped_nonfinite"] == 2
        np.testing.assert_array_equal(c.xyz, xyz[[0, 2]])
        np.testing.assert_allclose(c.rgb, rgb[[0, 2]] / 255.0)
        assert "dropped 2 of 4 points" in caplog.text
    p = _write(tmp_path, "n.ply", ply_bytes([vertex_element(xyz, rgb)]))
    assert len(read_ply(p)[0]) == 2 and read_cloud_file(p).meta["dropped_nonfinite"] == 2
    _error(_write(tmp_path, "all.ply", ply_bytes([vertex_element(xyz[[1, 3]])])), "all 2 points have NaN")


def test_pcd_viewpoint_is_recorded_in_the_output_frame(tmp_path):
    fields = [(k, "F", 4, XYZ[:, i]) for i, k in enumerate("xyz")]
    p = _write(tmp_path, "v.pcd", pcd_bytes(fields, viewpoint=(1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0)))
    assert read_cloud_file(p).meta["viewpoints"] == [[1.0, 2.0, 3.0]]
    assert read_cloud_file(p, up="y").meta["viewpoints"] == [[1.0, -3.0, 2.0]]
    assert "viewpoint_is_default" not in read_cloud_file(p).meta
    d = read_cloud_file(_write(tmp_path, "d.pcd", pcd_bytes(fields, viewpoint=(0, 0, 0, 1, 0, 0, 0))))
    assert d.meta["viewpoints"] == [[0.0, 0.0, 0.0]] and d.meta["viewpoint_is_default"]
    assert "viewpoints" not in read_cloud_file(_write(tmp_path, "n.pcd", pcd_bytes(fields))).meta
    _error(_write(tmp_path, "z.pcd", pcd_bytes(fields, viewpoint=(0, 0, 0, 0, 0, 0, 0))), "zero quaternion")
    _error(_write(tmp_path, "q.pcd", pcd_bytes(fields, viewpoint=(0, 0, "nan", 1, 0, 0, 0))), "VIEWPOINT")


# --- values beyond float32, bad headers and bodies ---------------------------------------------------
def test_coordinates_beyond_float32_are_refused(tmp_path):
    big = np.array([[1e39, 0.0, 0.0]])
    _error(_write(tmp_path, "a.ply", ply_bytes([vertex_element(big)], "ascii")), "float32 range")
    _error(_write(tmp_path, "d.ply", ply_bytes([vertex_element(big, xyz_type="double")])), "float32 range")
    _error(_write(tmp_path, "d.pcd", pcd_bytes([(k, "F", 8, big[:, i]) for i, k in enumerate("xyz")])),
           "float32 range")
    np.savez(tmp_path / "big.npz", format_version=1, xyz=big, rgb=np.zeros((1, 3)))
    with pytest.raises(InputFileError, match="float32 range"):
        PointCloud.load(tmp_path / "big.npz")


PLY_HEAD = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"


@pytest.mark.parametrize(("text", "match"), [
    ("ply\nformat ascii\nelement vertex 1\nproperty float x\nend_header\n", "malformed or repeated format"),
    ("ply\nformat ascii 1.0\nelement vertex\nend_header\n", "malformed element line"),
    ("ply\nformat ascii 1.0\nelement vertex two\nend_header\n", "non-negative integer"),
    ("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "non-negative integer"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n", "malformed property"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar x\nend_header\n", "malformed property"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown PLY property type"),
    ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element"),
    (PLY_HEAD + "end_header", "truncated"),
    (PLY_HEAD + "end_header\n1 2 3\n4 5\n", "row 1 has 2 values"),
    (PLY_HEAD + "end_header\n1 2 3\n", "truncated"),
    (PLY_HEAD + "end_header\n1 2 3\n4 5 x\n", "not a number"),
    (PLY_HEAD, "no 'end_header'"),
    ("ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
     "property float z\nend_header\n" + "\0" * 20, "truncated"),
    ("ply\nformat binary_middle_endian 1.0\nend_header\n", "unsupported PLY format"),
    ("ply\nformat ascii 1.0\nelement face 1\nproperty float x\nend_header\n1\n", "no vertex element"),
    ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
     "no points"),
    ("hello", "not a PLY"),
])
def test_bad_ply_files_get_clear_errors(tmp_path, text, match):
    _error(_write(tmp_path, "bad.ply", text.encode()), match)


PCD_HEAD = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"


@pytest.mark.parametrize(("text", "match"), [
    (PCD_HEAD.replace("SIZE 4 4 4", "SIZE 4 4") + "DATA ascii\n1 2 3\n4 5 6\n", "SIZE lists 2 values for 3"),
    (PCD_HEAD.replace("TYPE F F F", "TYPE F F") + "DATA ascii\n1 2 3\n4 5 6\n", "TYPE lists 2"),
    (PCD_HEAD.replace("COUNT 1 1 1", "COUNT 1 1") + "DATA ascii\n1 2 3\n4 5 6\n", "COUNT lists 2"),
    (PCD_HEAD.replace("SIZE 4 4 4", "SIZE 4 4 x") + "DATA ascii\n1 2 3\n4 5 6\n", "non-negative integer"),
    (PCD_HEAD.replace("POINTS 2", "POINTS -2") + "DATA ascii\n1 2 3\n4 5 6\n", "non-negative integer"),
    (PCD_HEAD.replace("POINTS 2", "POINTS") + "DATA ascii\n1 2 3\n4 5 6\n", "POINTS must hold one value"),
    (PCD_HEAD.replace("POINTS 2", "POINTS 3") + "DATA ascii\n1 2 3\n4 5 6\n", "WIDTH"),
    (PCD_HEAD + "DATA ascii\n1 2 3\n", "2 points but the ascii data has 1 rows"),
    (PCD_HEAD + "DATA ascii\n1 2 3\n4 5\n", "row 1 has 2 values"),
    (PCD_HEAD + "DATA binary\n" + "\0" * 10, "truncated"),
    (PCD_HEAD + "DATA binary_compressed\n", "truncated"),
    (PCD_HEAD + "DATA lzma\n", "unsupported PCD DATA"),
    (PCD_HEAD, "no DATA line"),
    (PCD_HEAD.replace("TYPE F F F", "TYPE F F Q") + "DATA ascii\n1 2 3\n4 5 6\n", "not supported"),
    (PCD_HEAD.replace("FIELDS x y z", "FIELDS x y y") + "DATA ascii\n1 2 3\n4 5 6\n", "twice"),
    (PCD_HEAD + "WIDTH 2\nDATA ascii\n1 2 3\n4 5 6\n", "appears twice"),
    (PCD_HEAD.replace("VERSION .7", "COLOUR 1") + "DATA ascii\n1 2 3\n4 5 6\n", "unknown header line"),
])
def test_bad_pcd_files_get_clear_errors(tmp_path, text, match):
    _error(_write(tmp_path, "bad.pcd", text.encode()), match)


def test_bad_npz_files_get_clear_errors(tmp_path):
    good = tmp_path / "good.npz"
    PointCloud(XYZ, np.zeros_like(XYZ), meta={"a": 1}).save(good)
    data = bytearray(good.read_bytes())
    with zipfile.ZipFile(good) as zf:
        info = zf.getinfo("xyz.npy")
    start = info.header_offset + 30 + len(info.filename) + int.from_bytes(data[info.header_offset + 28:][:2], "little")
    data[start + info.compress_size // 2] ^= 0xFF  # corrupt the compressed xyz member
    bad = [("crc.npz", bytes(data), "cannot be read|not a readable")]
    np.save(tmp_path / "a.npy", XYZ)
    bad.append(("renamed.npz", (tmp_path / "a.npy").read_bytes(), "not an archive"))
    for name, payload, match in bad:
        with pytest.raises(InputFileError, match=match):
            PointCloud.load(_write(tmp_path, name, payload))
    cases = {
        "object": dict(xyz=np.array([[1, 2, 3]], dtype=object), rgb=np.zeros((1, 3))),
        "strings": dict(xyz=np.array([["1", "2", "3"]]), rgb=np.zeros((1, 3))),
        "meta": dict(xyz=XYZ, rgb=np.zeros((3, 3)), meta_json=np.array("{not json")),
        "meta_list": dict(xyz=XYZ, rgb=np.zeros((3, 3)), meta_json=np.array("[1]")),
        "deep": dict(xyz=XYZ, rgb=np.zeros((3, 3)), meta_json=np.array("[" * 100_000 + "]" * 100_000)),
        "colour": dict(xyz=XYZ, rgb=np.full((3, 3), 2.0)),
        "version": dict(xyz=XYZ, rgb=np.zeros((3, 3)), format_version=np.array("1")),
        "shape": dict(xyz=XYZ[:, :2], rgb=np.zeros((3, 2))),
        "truth": dict(xyz=XYZ, rgb=np.zeros((3, 3)), truth_part_index=np.zeros(3, np.int32)),
        "unknown": dict(xyz=XYZ, rgb=np.zeros((3, 3)), xzy=XYZ),
    }
    for name, arrays in cases.items():
        arrays.setdefault("format_version", np.array(1))
        np.savez(tmp_path / f"{name}.npz", **arrays)
        with pytest.raises(InputFileError) as err:
            PointCloud.load(tmp_path / f"{name}.npz")
            pytest.fail(name)
        assert "\n" not in str(err.value), name


def test_npz_nan_points_dropped_with_their_truth(tmp_path):
    from houseditto.types import PointTruth

    xyz = XYZ.copy()
    xyz[1] = np.nan
    truth = PointTruth(np.zeros(3, np.int32), np.array([-1, -1, -1], np.int32))
    PointCloud(xyz, np.zeros_like(xyz), truth, {"a": 1}).save(tmp_path / "c.npz")
    c = PointCloud.load(tmp_path / "c.npz")
    assert len(c) == 2 and len(c.truth.part_index) == 2
    assert c.meta == {"a": 1, "dropped_nonfinite": 1}


def test_absurd_paths_get_clear_errors(tmp_path):
    for p in ("x" * 100_000 + ".ply", str(tmp_path / "a\0b.ply"), str(tmp_path / ("y" * 300 + ".pcd"))):
        with pytest.raises(InputFileError) as err:
            read_cloud_file(p)
        assert len(str(err.value)) < 1000 and "\n" not in str(err.value)
    with pytest.raises(InputFileError, match="no such file"):
        read_pcd(tmp_path / "missing.pcd")
    with pytest.raises(InputFileError, match="unsupported cloud format"):
        read_cloud_file(tmp_path / "scan.xyz")
