"""Tests for the offline HTML point-cloud viewer (houseditto.viz.html_viewer)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

from houseditto.viz.html_viewer import (
    Arrow,
    CloudLayer,
    render_viewer_html,
    write_viewer_html,
)

BG = np.array([38, 38, 38])


def _cube(n_side: int = 12, center=(0.0, 0.0, 0.0), half: float = 0.5) -> np.ndarray:
    g = np.linspace(-half, half, n_side)
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3) + np.asarray(center)


def _layer(xyz: np.ndarray, name: str = "cloud", color=(1.0, 0.0, 0.0), visible: bool = True) -> CloudLayer:
    return CloudLayer(name, xyz, np.tile(np.asarray(color, dtype=float), (len(xyz), 1)), visible=visible)


def _payload(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="hd-data">(.*?)</script>', page, re.S)
    assert m, "data block missing"
    return json.loads(m.group(1))


def _decode_layer(payload: dict, i: int) -> tuple[np.ndarray, np.ndarray]:
    layer = payload["layers"][i]
    q = np.frombuffer(base64.b64decode(layer["q"]), dtype="<u2")
    c = np.frombuffer(base64.b64decode(layer["c"]), dtype=np.uint8)
    assert q.size == layer["n"] * 3 and c.size == layer["n"] * 3
    xyz = np.asarray(payload["bmin"]) + q.reshape(-1, 3) * np.asarray(payload["scale"])
    return xyz, c.reshape(-1, 3)


def test_page_references_no_network():
    page = render_viewer_html([_layer(_cube())], "t", arrows=[Arrow(np.zeros(3), np.array([0, 0, 1.0]))])
    assert "http://" not in page and "https://" not in page
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(\w+:)?//""", page, re.I)
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.I)
    assert not re.search(r"<link\b", page, re.I)
    for api in ("fetch(", "XMLHttpRequest", "import(", "WebSocket", "EventSource"):
        assert api not in page
    assert "<canvas" in page and "getContext" in page


def test_payload_size_and_roundtrip():
    rng = np.random.default_rng(0)
    xyz = rng.uniform([-3.0, 100.0, 0.0], [4.0, 110.0, 2.5], size=(1234, 3))
    rgb = rng.uniform(0, 1, size=(1234, 3))
    payload = _payload(render_viewer_html([CloudLayer("a", xyz, rgb)], "t"))
    layer = payload["layers"][0]
    assert layer["n"] == 1234
    assert len(base64.b64decode(layer["q"])) == 1234 * 3 * 2  # uint16 xyz
    assert len(base64.b64decode(layer["c"])) == 1234 * 3  # uint8 rgb
    dec_xyz, dec_rgb = _decode_layer(payload, 0)
    step = np.asarray(payload["scale"])
    assert np.all(np.abs(dec_xyz - xyz) <= step / 2 + 1e-9)
    assert np.allclose(payload["bmin"], xyz.min(axis=0))
    assert np.all(np.abs(dec_rgb / 255.0 - rgb) <= 0.5 / 255 + 1e-9)


def test_layers_visibility_and_empty_layer():
    a, b = _cube(5), _cube(4, center=(2, 0, 0))
    empty = CloudLayer("empty", np.zeros((0, 3)), np.zeros((0, 3)))
    page = render_viewer_html([_layer(a, "a"), empty, _layer(b, "b", visible=False)], "t")
    payload = _payload(page)
    assert [(L["name"], L["n"], L["visible"]) for L in payload["layers"]] == [
        ("a", 125, True), ("empty", 0, True), ("b", 64, False)]
    assert 'data-layer="2">' in page and 'data-layer="0" checked>' in page
    # degenerate (flat) bbox axis still round-trips
    flat = np.column_stack([np.linspace(0, 1, 10), np.zeros(10), np.full(10, 2.0)])
    dec, _ = _decode_layer(_payload(render_viewer_html([_layer(flat)], "t")), 0)
    assert np.allclose(dec, flat, atol=1e-4)


def test_subsampling_is_bounded_deterministic_and_reported():
    big, small = _cube(30), _cube(10, center=(3, 0, 0))  # 27000 + 1000 points
    layers = [_layer(big, "big"), _layer(small, "small", color=(0, 1, 0))]
    page = render_viewer_html(layers, "t", max_points=5000)
    assert page == render_viewer_html(layers, "t", max_points=5000)
    payload = _payload(page)
    counts = [L["n"] for L in payload["layers"]]
    assert sum(counts) <= 5000 and sum(counts) >= 4990
    assert counts[1] > 0 and abs(counts[0] / counts[1] - 27.0) < 1.0  # proportional shares
    assert "subsampled" in page and "28000" in page
    dec, _ = _decode_layer(payload, 0)
    idx = (np.arange(counts[0]) * len(big)) // counts[0]
    assert np.allclose(dec, big[idx], atol=1e-3)  # evenly spaced original points
    assert "subsampled" not in render_viewer_html(layers, "t", max_points=28000)


@pytest.mark.parametrize(
    ("layers", "arrows", "kwargs", "match"),
    [
        ([], (), {}, "nothing to draw"),
        ([CloudLayer("e", np.zeros((0, 3)), np.zeros((0, 3)))], (), {}, "nothing to draw"),
        ([CloudLayer("a", np.zeros((5, 2)), np.zeros((5, 3)))], (), {}, r"xyz must have shape \(N, 3\)"),
        ([CloudLayer("a", np.zeros(3), np.zeros(3))], (), {}, r"xyz must have shape \(N, 3\)"),
        ([CloudLayer("a", np.array([[0, 0, np.nan]]), np.zeros((1, 3)))], (), {}, "xyz must be finite"),
        ([CloudLayer("a", np.zeros((5, 3)), np.zeros((4, 3)))], (), {}, "rgb must have shape"),
        ([CloudLayer("a", np.zeros((2, 3)), np.full((2, 3), 255.0))], (), {}, r"rgb must lie in \[0, 1\]"),
        ([_layer(_cube(3))], [Arrow(np.zeros(3), np.zeros(3))], {}, "direction must be non-zero"),
        ([_layer(_cube(3))], [Arrow(np.zeros(2), np.ones(3))], {}, "origin"),
        ([_layer(_cube(3))], (), {"max_points": 0}, "max_points"),
    ],
)
def test_bad_input_raises_value_error(layers, arrows, kwargs, match):
    with pytest.raises(ValueError, match=match) as info:
        render_viewer_html(layers, "t", arrows=arrows, **kwargs)
    assert "\n" not in str(info.value)


def test_title_info_and_names_are_escaped():
    evil = '<script>alert("x")</script> & co'
    page = render_viewer_html(
        [_layer(_cube(3), name="</script><b>layer")], evil, info={"<k>": "<img onerror=1>", "n": "5"}
    )
    assert "<script>alert" not in page and "<img" not in page and "<b>layer" not in page
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; co" in page
    assert f"<title>{'&lt;script&gt;'}" in page
    assert "&lt;k&gt;:" in page and "&lt;img onerror=1&gt;" in page
    assert page.count("</script>") == 2  # only the data block and the viewer script close
    assert _payload(page)["layers"][0]["name"] == "</script><b>layer"


def test_arrows_segments_and_labels():
    hinge = Arrow(np.array([1.0, 2, 3]), np.array([0, 0, 5.0]), length=2.0, color=(0, 1, 0), label="hinge")
    arrows = [hinge, Arrow(np.zeros(3), np.array([1.0, 0, 0]))]
    page = render_viewer_html([_layer(_cube(3))], "t", arrows=arrows)
    lines = _payload(page)["lines"]
    p = np.asarray(lines["p"]).reshape(-1, 3)
    assert p.shape == (20, 3) and len(lines["c"]) == 60
    assert np.allclose(p[0], [1, 2, 3]) and np.allclose(p[1], [1, 2, 5])  # shaft has the requested length
    assert 'style="color:rgb(0,255,0)">&#8594; hinge' in page and "arrow 1" in page


def test_write_viewer_html_and_page_size(tmp_path):
    rng = np.random.default_rng(1)
    n = 100_000
    layers = [CloudLayer("scan", rng.normal(size=(n, 3)), rng.uniform(size=(n, 3)))]
    out = tmp_path / "sub" / "viewer.html"
    write_viewer_html(out, layers, "scan", info={"frames": "3"})
    text = out.read_text(encoding="utf-8")
    assert text == render_viewer_html(layers, "scan", info={"frames": "3"})
    assert len(text.encode()) < n * 9 * 4 / 3 + 40_000  # 9 bytes/point, base64, plus the page itself


# ---------------------------------------------------------------------------------------------------------
# Browser test: headless Chromium screenshot of a red cube.


def _chromium() -> str | None:
    if Path("/usr/bin/chromium").exists():
        return "/usr/bin/chromium"
    return shutil.which("chromium")


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def _decode_png(data: bytes) -> np.ndarray:
    """(H, W, 3) uint8 from an 8-bit RGB/RGBA non-interlaced PNG, with zlib + numpy only."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, hdr = 8, [], None
    while pos < len(data):
        (length,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        chunk = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat.append(chunk)
        elif kind == b"IEND":
            break
    assert hdr is not None
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and ctype in (2, 6) and interlace == 0, hdr
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(b"".join(idat))
    stride = w * bpp
    img = np.zeros((h, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(h):
        ftype, row = raw[y * (stride + 1)], np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1)
        if ftype == 0:
            cur = row.copy()
        elif ftype == 1:  # Sub: running sum per channel, mod 256
            cur = (np.cumsum(row.reshape(w, bpp).astype(np.int64), axis=0) % 256).astype(np.uint8).ravel()
        elif ftype == 2:
            cur = row + prev
        else:
            out, r, up = bytearray(stride), row.tolist(), prev.tolist()
            for i in range(stride):
                a = out[i - bpp] if i >= bpp else 0
                c = up[i - bpp] if i >= bpp else 0
                pred = (a + up[i]) // 2 if ftype == 3 else _paeth(a, up[i], c)
                out[i] = (r[i] + pred) & 0xFF
            cur = np.frombuffer(bytes(out), dtype=np.uint8)
        img[y], prev = cur, cur
    return img.reshape(h, w, bpp)[:, :, :3]


@pytest.mark.skipif(_chromium() is None, reason="chromium not installed")
def test_chromium_screenshot_shows_cloud(tmp_path):
    cube = _cube(16, center=(5.0, -2.0, 1.0), half=0.6)
    page = tmp_path / "cube.html"
    write_viewer_html(page, [_layer(cube, "red cube")], "red cube")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--window-size=800,600", "--virtual-time-budget=5000"]
    png = tmp_path / "shot.png"
    subprocess.run([_chromium(), *flags, f"--user-data-dir={tmp_path / 'ud1'}", f"--screenshot={png}",
                    page.as_uri()], capture_output=True, timeout=120, check=False)
    assert png.exists(), "chromium wrote no screenshot"
    img = _decode_png(png.read_bytes()).astype(int)
    assert img.shape[:2] == (600, 800)
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    assert red.sum() > 5000, f"only {red.sum()} red pixels"
    non_bg = np.abs(img - BG).max(axis=-1) > 12
    assert non_bg.sum() < 0.9 * non_bg.size  # not a blank/garbage frame
    assert np.abs(img[-5:, -5:] - BG).max() <= 3  # corner shows the dark grey background
    ys, xs = np.nonzero(red)
    assert 200 < xs.mean() < 600 and 150 < ys.mean() < 450  # cloud is framed near the centre

    dom = subprocess.run([_chromium(), *flags, f"--user-data-dir={tmp_path / 'ud2'}", "--dump-dom",
                          page.as_uri()], capture_output=True, text=True, timeout=120, check=False).stdout
    body = re.search(r"<body[^>]*>", dom)
    assert body, dom[:500]
    assert 'data-ready="1"' in body.group(0)
    assert f'data-points-drawn="{len(cube)}"' in body.group(0)


def _shoot(page: Path, tmp_path: Path, tag: str) -> tuple[np.ndarray, str]:
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--window-size=800,600", "--virtual-time-budget=5000"]
    png = tmp_path / f"{tag}.png"
    subprocess.run([_chromium(), *flags, f"--user-data-dir={tmp_path / (tag + '1')}", f"--screenshot={png}",
                    page.as_uri()], capture_output=True, timeout=120, check=False)
    dom = subprocess.run([_chromium(), *flags, f"--user-data-dir={tmp_path / (tag + '2')}", "--dump-dom",
                          page.as_uri()], capture_output=True, text=True, timeout=120, check=False).stdout
    assert png.exists(), "chromium wrote no screenshot"
    return _decode_png(png.read_bytes()).astype(int), dom


@pytest.mark.skipif(_chromium() is None, reason="chromium not installed")
def test_chromium_joint_slider_moves_the_part(tmp_path):
    """A layer on a prismatic joint is drawn where its joint value puts it (slider start value)."""
    from houseditto.viz.html_viewer import LayerJoint

    still = _layer(_cube(10, center=(0.0, -1.5, 0.0), half=0.3), "static", color=(0.0, 1.0, 0.0))
    xs = []
    for value in (0.0, 2.0):
        joint = LayerJoint("slide", "prismatic", (0.0, 1.0, 0.0), (0.0, 0.0, 0.0), 0.0, 2.0, value)
        part = CloudLayer("part", _cube(10, half=0.3), np.tile([1.0, 0.0, 0.0], (1000, 1)), joint=joint)
        page = tmp_path / f"joint_{value}.html"
        write_viewer_html(page, [still, part], "joint")
        img, dom = _shoot(page, tmp_path, f"v{value}")
        red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
        assert red.sum() > 500, red.sum()
        xs.append(np.nonzero(red)[1].mean())
        assert f'data-joint-values=",{value:.4f}"' in dom
        assert 'data-joint="1"' in page.read_text() and "animate joints" in page.read_text()
    assert abs(xs[1] - xs[0]) > 60, xs  # moved 2 m across the view


@pytest.mark.skipif(_chromium() is None, reason="chromium not installed")
def test_chromium_twin_viewer_draws_static_and_parts(tmp_path):
    from houseditto.pipeline.scene_model import DiscoveredPart, SceneModel
    from houseditto.viz.scene_views import write_twin_viewer

    wall = _cube(12, center=(0.0, 0.0, 1.0), half=1.0)
    wall = wall[np.abs(wall[:, 0] + 1.0) < 1e-6]  # the x = -1 face
    door = _cube(12, center=(0.0, 0.0, 0.5), half=0.4)
    door = door[np.abs(door[:, 0] - 0.4) < 1e-6]
    part = DiscoveredPart(0, "revolute", np.array([0.0, 0.0, 1.0]), np.array([0.4, -0.4, 0.5]), (0.0, 1.2),
                          door.astype(np.float32), door.astype(np.float32), 1.2, "geometry")
    model = SceneModel([part], wall, np.full_like(wall, 0.5), "test")
    page = write_twin_viewer(model, tmp_path / "viewer.html", "twin")
    img, dom = _shoot(page, tmp_path, "twin")
    non_bg = np.abs(img - BG).max(axis=-1) > 12
    assert non_bg.sum() > 3000
    assert 'data-ready="1"' in dom and "data-joint-values" in dom
    assert "http://" not in page.read_text() and "https://" not in page.read_text()
