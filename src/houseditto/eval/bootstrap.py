"""Bootstrap intervals over scenes for the benchmark's headline numbers.

Every headline number is a pooled ratio over scenes, Σ_s a_s / Σ_s b_s: precision (hits / hotspots
tried), coverage (parts opened / parts), discovery recall (parts found / true parts) and precision
(parts found / parts reported), mean IoU and mean errors (Σ values / number of rows). Its 95% interval
resamples the *scenes* with replacement (the scenes are the independent units; interactions within a
scene are not) and takes the 2.5th and 97.5th percentiles of the pooled ratio over the resamples.
Resamples whose denominator is 0 are left out. The resample indices depend only on the number of
scenes and the seed, so the intervals are a pure function of the per-scene results.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BootstrapConfig:
    """How the intervals are drawn."""

    resamples: int = 2000
    """Resamples of the scene set."""
    seed: int = 0
    """Seed of the resampling."""
    level: float = 0.95
    """Coverage of the interval (two-sided, percentile method)."""


class SceneBootstrap:
    """Resamples of ``n_scenes`` scene indices, shared by every statistic of one report."""

    def __init__(self, n_scenes: int, cfg: BootstrapConfig = BootstrapConfig()):
        self.cfg = cfg
        rng = np.random.default_rng(cfg.seed)
        self.idx = rng.integers(0, n_scenes, size=(cfg.resamples, n_scenes)) if n_scenes else None

    def ratio(self, num, den) -> tuple[float, float, float]:
        """(value, lo, hi) of Σ num / Σ den over scenes (``num``, ``den``: (S,) per scene); NaN when undefined."""
        num, den = np.asarray(num, np.float64), np.asarray(den, np.float64)
        value = float(num.sum() / den.sum()) if den.sum() > 0 else float("nan")
        if self.idx is None or not np.isfinite(value):
            return value, float("nan"), float("nan")
        n, d = num[self.idx].sum(axis=1), den[self.idx].sum(axis=1)
        ok = d > 0
        r = n[ok] / d[ok]
        alpha = (1.0 - self.cfg.level) / 2.0
        lo, hi = np.quantile(r, [alpha, 1.0 - alpha])
        return value, float(lo), float(hi)
