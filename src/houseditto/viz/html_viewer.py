"""Self-contained offline HTML viewer for coloured 3D point clouds.

The page is one HTML file with inline CSS, data and JavaScript (``viewer.js`` next to this module); it
fetches nothing and works from ``file://``. Rendering uses WebGL1 (``gl.POINTS`` for clouds, ``gl.LINES``
for arrows) with a CPU canvas-2D fallback when WebGL is unavailable.

Embedded data (JSON in ``<script type="application/json" id="hd-data">``):

* ``bmin`` (3,) and ``scale`` (3,): metres, world frame. A point is ``xyz = bmin + q * scale`` with ``q``
  the uint16 quantised coordinate; ``scale = (bbox max - bbox min) / 65535`` over all drawn points.
* ``layers[i].q``: base64 of ``n * 3`` little-endian uint16 (x, y, z interleaved), ``layers[i].c``: base64
  of ``n * 3`` uint8 rgb, ``layers[i].n``: point count after subsampling, ``layers[i].visible``.
* ``lines.p`` / ``lines.c``: flat float lists of arrow line-segment vertices (metres, world frame) and
  their rgb in [0, 1].

The page sets ``document.body.dataset.pointsDrawn`` (points submitted in the last frame) after each draw and
``document.body.dataset.ready = "1"`` after the first frame.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from houseditto.io_utils import atomic_write_text

_QMAX = 65535
_BG_RGB = (38, 38, 38)  # dark grey background, 0-255


@dataclass
class Arrow:
    """A 3D arrow (line + small head), e.g. a joint axis.

    ``origin`` (3,) metres, world frame (z up); ``direction`` (3,) any non-zero length, the arrow is drawn
    ``length`` metres long along it; ``color`` rgb in [0, 1]; ``label`` is listed in the info panel.
    """

    origin: np.ndarray
    direction: np.ndarray
    length: float = 0.5
    color: tuple[float, float, float] = (1.0, 0.2, 0.2)
    label: str = ""


@dataclass(frozen=True)
class LayerJoint:
    """A joint that moves a layer rigidly, driven by a slider: ``joint_type`` 'revolute' (rotation
    about ``axis`` (3,) through ``pivot`` (3,) m, radians) or 'prismatic' (translation along ``axis``,
    metres), between ``lower`` and ``upper``, starting at ``value``. World frame."""

    name: str
    joint_type: str
    axis: tuple[float, float, float]
    pivot: tuple[float, float, float]
    lower: float
    upper: float
    value: float = 0.0

    def to_payload(self) -> dict:
        return {"name": self.name, "type": self.joint_type, "axis": [float(v) for v in self.axis],
                "pivot": [float(v) for v in self.pivot], "lower": float(self.lower), "upper": float(self.upper),
                "value": float(self.value)}


def _shown_range(j: LayerJoint) -> str:
    """A joint's range as people read it: degrees for a revolute joint, centimetres for a prismatic one
    (the slider itself runs in radians or metres, the joint's own units)."""
    if j.joint_type == "revolute":
        return f"{np.rad2deg(j.lower):.0f}–{np.rad2deg(j.upper):.0f}°"
    return f"{100 * j.lower:.0f}–{100 * j.upper:.0f} cm"


@dataclass
class CloudLayer:
    """One named, toggleable point set: ``xyz`` (N, 3) metres, world frame z-up; ``rgb`` (N, 3) in [0, 1];
    ``joint``: optional, moves the layer with a slider."""

    name: str
    xyz: np.ndarray
    rgb: np.ndarray
    visible: bool = True
    joint: LayerJoint | None = None


def _check_layer(i: int, layer: CloudLayer) -> tuple[np.ndarray, np.ndarray]:
    """Validated float64 copies of ``(xyz, rgb)``, both (N, 3); raises ``ValueError`` naming the problem."""
    if not isinstance(layer, CloudLayer):
        raise ValueError(f"layers[{i}] must be a CloudLayer, got {type(layer).__name__}")
    tag = f"layer {i} ({layer.name!r})"
    try:
        xyz = np.asarray(layer.xyz, dtype=np.float64)
        rgb = np.asarray(layer.rgb, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{tag}: xyz/rgb must be numeric arrays ({exc})") from None
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"{tag}: xyz must have shape (N, 3), got {xyz.shape}")
    if not np.isfinite(xyz).all():
        bad = int((~np.isfinite(xyz)).any(axis=1).sum())
        raise ValueError(f"{tag}: xyz must be finite, {bad} point(s) contain NaN/inf")
    if rgb.shape != xyz.shape:
        raise ValueError(f"{tag}: rgb must have shape (N, 3) = {xyz.shape} matching xyz, got {rgb.shape}")
    if rgb.size and not np.isfinite(rgb).all():
        raise ValueError(f"{tag}: rgb must be finite")
    if rgb.size and (rgb.min() < -1e-6 or rgb.max() > 1 + 1e-6):
        raise ValueError(
            f"{tag}: rgb must lie in [0, 1], got range [{rgb.min():g}, {rgb.max():g}]"
            " (divide 0-255 colours by 255)"
        )
    return xyz, rgb


def _check_arrow(i: int, arrow: Arrow) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    if not isinstance(arrow, Arrow):
        raise ValueError(f"arrows[{i}] must be an Arrow, got {type(arrow).__name__}")
    origin = np.asarray(arrow.origin, dtype=np.float64)
    direction = np.asarray(arrow.direction, dtype=np.float64)
    color = np.asarray(arrow.color, dtype=np.float64)
    length = float(arrow.length)
    if origin.shape != (3,) or not np.isfinite(origin).all():
        raise ValueError(f"arrow {i}: origin must be a finite (3,) vector, got shape {origin.shape}")
    if direction.shape != (3,) or not np.isfinite(direction).all():
        raise ValueError(f"arrow {i}: direction must be a finite (3,) vector, got shape {direction.shape}")
    norm = float(np.linalg.norm(direction))
    if norm < 1e-12:
        raise ValueError(f"arrow {i}: direction must be non-zero")
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"arrow {i}: length must be a positive finite number, got {arrow.length!r}")
    if color.shape != (3,) or not np.isfinite(color).all() or color.min() < 0 or color.max() > 1:
        raise ValueError(f"arrow {i}: color must be 3 floats in [0, 1], got {arrow.color!r}")
    return origin, direction / norm, length, color


def _even_indices(n: int, k: int) -> np.ndarray:
    """``k`` strictly increasing, evenly spaced indices into ``range(n)`` (``k <= n``)."""
    return (np.arange(k, dtype=np.int64) * n) // max(k, 1)


def _allocate(counts: list[int], max_points: int) -> list[int]:
    """Per-layer kept counts, proportional to ``counts``, summing to ``min(sum(counts), max_points)``."""
    total = sum(counts)
    if total <= max_points:
        return list(counts)
    exact = [c * max_points / total for c in counts]
    keep = [int(e) for e in exact]
    order = sorted(range(len(counts)), key=lambda j: exact[j] - keep[j], reverse=True)
    for j in order[: max_points - sum(keep)]:
        keep[j] += 1
    return keep


def _arrow_segments(origin, unit, length, color) -> tuple[list[float], list[float]]:
    """Line-segment vertices (shaft + 4 head strokes), world metres, and their rgb."""
    tip = origin + unit * length
    helper = np.array([0.0, 0.0, 1.0]) if abs(unit[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(unit, helper)
    a /= np.linalg.norm(a)
    b = np.cross(unit, a)
    head, spread = 0.2 * length, 0.08 * length
    verts = [origin, tip]
    for side in (a, -a, b, -b):
        verts += [tip, tip - unit * head + side * spread]
    pts = [round(float(v), 6) for vert in verts for v in vert]
    return pts, [round(float(c), 4) for c in color] * len(verts)


def _b64(arr: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(arr).tobytes()).decode("ascii")


def _css_rgb(color) -> str:
    return "rgb({},{},{})".format(*(round(float(c) * 255) for c in color))


_CSS = """
html, body { margin: 0; height: 100%; overflow: hidden; background: rgb(38,38,38); }
#hd-canvas { position: fixed; left: 0; top: 0; width: 100vw; height: 100vh; display: block;
  touch-action: none; }
#hd-panel { position: fixed; left: 8px; top: 8px; max-width: 340px; max-height: calc(100vh - 32px);
  overflow: auto; padding: 8px 10px; background: rgba(0,0,0,0.55); color: #ddd;
  font: 12px/1.45 system-ui, sans-serif; border-radius: 4px; }
#hd-panel h1 { font-size: 14px; margin: 0 0 4px 0; color: #fff; }
#hd-panel table { border-collapse: collapse; margin-top: 4px; }
#hd-panel td { padding: 0 6px 0 0; vertical-align: top; }
#hd-panel .k { color: #999; }
#hd-panel .note { color: #e8c060; }
#hd-panel .help { color: #888; margin-top: 4px; }
#hd-panel label { display: block; cursor: pointer; }
"""


def render_viewer_html(
    layers: Sequence[CloudLayer],
    title: str,
    arrows: Sequence[Arrow] = (),
    info: dict[str, str] | None = None,
    max_points: int = 400_000,
) -> str:
    """Return a self-contained HTML page showing ``layers`` (and ``arrows``) in an orbitable 3D view.

    ``layers``: point sets, ``xyz`` (N, 3) metres world frame z-up, ``rgb`` (N, 3) in [0, 1].
    ``arrows``: drawn as lines with a head, labels listed in the info panel. ``info``: extra key: value rows.
    If the total point count exceeds ``max_points`` every layer is subsampled deterministically (evenly
    spaced indices, proportional shares) and the info panel says so. Raises ``ValueError`` on bad input.
    """
    if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) or max_points < 1:
        raise ValueError(f"max_points must be a positive integer, got {max_points!r}")
    layers = list(layers)
    checked = [_check_layer(i, layer) for i, layer in enumerate(layers)]
    counts = [len(xyz) for xyz, _ in checked]
    total = sum(counts)
    if total == 0:
        raise ValueError("nothing to draw")
    checked_arrows = [_check_arrow(i, a) for i, a in enumerate(arrows)]
    keep = _allocate(counts, int(max_points))
    kept = []
    for (xyz, rgb), n, k in zip(checked, counts, keep, strict=True):
        idx = _even_indices(n, k)
        kept.append((xyz[idx], rgb[idx]))

    nonempty = np.concatenate([xyz for xyz, _ in kept if len(xyz)], axis=0)
    lo, hi = nonempty.min(axis=0), nonempty.max(axis=0)
    extent = hi - lo
    safe = np.where(extent > 0, extent, 1.0)
    payload_layers = []
    for layer, (xyz, rgb) in zip(layers, kept, strict=True):
        q = np.clip(np.rint((xyz - lo) / safe * _QMAX), 0, _QMAX).astype("<u2")
        c = np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8)
        entry = {"name": str(layer.name), "n": len(xyz), "visible": bool(layer.visible), "q": _b64(q), "c": _b64(c)}
        if layer.joint is not None:
            entry["joint"] = layer.joint.to_payload()
        payload_layers.append(entry)
    line_p: list[float] = []
    line_c: list[float] = []
    for origin, unit, length, color in checked_arrows:
        p, c = _arrow_segments(origin, unit, length, color)
        line_p += p
        line_c += c
    payload = {"bmin": lo.tolist(), "scale": (extent / _QMAX).tolist(), "bg": list(_BG_RGB),
               "layers": payload_layers, "lines": {"p": line_p, "c": line_c}}
    data_json = json.dumps(payload, separators=(",", ":")).replace("<", "\\u003c")

    esc = html.escape
    drawn = sum(keep)
    rows = [f"<h1>{esc(str(title))}</h1>",
            f'<div>points shown: <span id="hd-count">{drawn}</span> of {drawn} embedded'
            f" ({total} input)</div>"]
    if drawn < total:
        rows.append(f'<div class="note">subsampled: {drawn} of {total} points kept '
                    f"(evenly spaced, max_points={int(max_points)})</div>")
    for i, (layer, n, k) in enumerate(zip(layers, counts, keep, strict=True)):
        chk = " checked" if layer.visible else ""
        cnt = f"{k}" if k == n else f"{k} of {n}"
        rows.append(f'<label><input type="checkbox" data-layer="{i}"{chk}> {esc(str(layer.name))}'
                    f" ({cnt})</label>")
    for i, layer in enumerate(layers):
        j = layer.joint
        if j is None:
            continue
        span = _shown_range(j)
        rows.append(f'<label>{esc(j.name)} ({esc(j.joint_type)}, {span}) '
                    f'<input type="range" data-joint="{i}" min="{j.lower:.6g}" max="{j.upper:.6g}" '
                    f'step="{max((j.upper - j.lower) / 100.0, 1e-5):.6g}" value="{j.value:.6g}"> '
                    f'<span data-joint-shown="{i}"></span></label>')
    if any(layer.joint is not None for layer in layers):
        rows.append('<div><button id="hd-animate" type="button">animate joints</button></div>')
    rows.append('<div>point size <input type="range" id="hd-size" min="1" max="10" step="0.5" value="2"> '
                '<button id="hd-reset" type="button">reset view</button></div>')
    if info:
        rows.append("<table>" + "".join(f'<tr><td class="k">{esc(str(k))}:</td><td>{esc(str(v))}</td></tr>'
                                        for k, v in info.items()) + "</table>")
    for i, (arrow, (_, _, _, color)) in enumerate(zip(arrows, checked_arrows, strict=True)):
        label = esc(str(arrow.label)) if arrow.label else f"arrow {i}"
        rows.append(f'<div style="color:{_css_rgb(color)}">&#8594; {label}</div>')
    rows.append('<div class="help">left-drag: orbit &middot; right/shift-drag: pan'
                " &middot; wheel: zoom</div>")

    js = resources.files("houseditto.viz").joinpath("viewer.js").read_text(encoding="utf-8")
    if "</script" in js.lower():
        raise RuntimeError("viewer.js must not contain a closing script tag")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(str(title))}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        '<canvas id="hd-canvas"></canvas>\n<div id="hd-panel">\n' + "\n".join(rows) + "\n</div>\n"
        f'<script type="application/json" id="hd-data">{data_json}</script>\n'
        f"<script>\n{js}</script>\n</body>\n</html>\n"
    )


def write_viewer_html(
    path: str | Path,
    layers: Sequence[CloudLayer],
    title: str,
    arrows: Sequence[Arrow] = (),
    info: dict[str, str] | None = None,
    max_points: int = 400_000,
) -> None:
    """Render the viewer (see :func:`render_viewer_html`) and write it atomically to ``path``."""
    page = render_viewer_html(layers, title, arrows=arrows, info=info, max_points=max_points)
    atomic_write_text(path, page)
