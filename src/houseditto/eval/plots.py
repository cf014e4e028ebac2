"""The benchmark's picture: Tables I and II as bars with their bootstrap intervals (``benchmark.png``).

Left, Table I per method: precision at N (the first N hotspots per scene, each pulled from the
scanned state), the loop's own hit rate, and coverage of the prismatic and of the revolute parts
opened past 30°. Right, Table II per method: the mean axis error (deg) of the revolute and the
prismatic joints. Whiskers are the 95% intervals over scenes of ``t["ci"]``; a number a method does
not have is left out. Needs matplotlib (the ``bench`` or ``dev`` extra); without it no picture is
written and the tables are unchanged.
"""

from __future__ import annotations

import logging
from pathlib import Path

log = logging.getLogger("houseditto")

TABLE1_BARS = (("precision", "precision@N"), ("loop_hit_rate", "loop hit rate"), ("prismatic", "prismatic covered"),
               ("revolute_30", "revolute > 30° covered"))
"""Table I's bars: (row key, label)."""
TABLE2_BARS = (("revolute_axis_deg_mean", "revolute axis°"), ("prismatic_axis_deg_mean", "prismatic axis°"))
"""Table II's bars: (row key, label)."""
BAR_WIDTH = 0.8
"""Width of one method's group of bars (in units of the gap between groups)."""


def _bars(ax, rows: dict, bars, ylabel: str) -> None:
    methods = list(rows)
    width = BAR_WIDTH / len(bars)
    for j, (key, label) in enumerate(bars):
        xs, values, low, high = [], [], [], []
        for i, m in enumerate(methods):
            v = rows[m].get(key)
            if v is None or v != v:
                continue
            lo, hi = rows[m].get("ci", {}).get(key, (v, v))
            xs.append(i + (j - (len(bars) - 1) / 2) * width)
            values.append(v)
            low.append(max(v - lo, 0.0))
            high.append(max(hi - v, 0.0))
        ax.bar(xs, values, width, yerr=[low, high], capsize=2, label=label)
    ax.set_xticks(range(len(methods)), methods, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)


def benchmark_figure(t: dict, path: str | Path, title: str = "") -> Path | None:
    """Write the picture of the tables ``t`` (:func:`houseditto.eval.tables.tables`) to ``path``
    (PNG); returns the path, or None when matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:
        log.info("no benchmark.png: it needs matplotlib (pip install 'houseditto[bench]')")
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from houseditto.io_utils import atomic_write_png

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    _bars(left, t.get("table1", {}), TABLE1_BARS, "fraction")
    left.set_ylim(0, 1.05)
    left.set_title("Table I: where the robot pulls", fontsize=9)
    _bars(right, t.get("table2", {}), TABLE2_BARS, "mean axis error (deg)")
    right.set_title("Table II: the joints of the parts found", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return atomic_write_png(path, fig)
