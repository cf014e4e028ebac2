"""Test-time adaptation: the robot's own outcomes in this scene re-rank what it has not tried yet.

Every tried hotspot is a label (its pulls moved a part, or nothing moved). Each candidate is described
by the verifier's features of its scan window (:meth:`~houseditto.models.verifier.HotspotVerifier.embed`,
L2-normalised), and its adapted score is its prior score shrunk towards the outcomes of its nearest
tried neighbours in that space::

    adapted = (prior_weight · score + Σ_k w_k · moved_k) / (prior_weight + Σ_k w_k),
    w_k = exp((cos(e, e_k) − 1) / temperature)      over the ``neighbours`` most similar tries

so a try like nothing tried so far keeps its own score, and candidates that look like the failures
(a carcass side, a worktop edge) sink while those that look like a success (another front of that
kind) rise. The queue of hotspots and the order of the coverage phase's tiles both follow it. With no
features (no verifier) the ranker keeps every score as it is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from houseditto.pipeline.hotspots import Hotspot


@dataclass(frozen=True)
class AdaptConfig:
    """The test-time re-ranking (module docstring)."""

    enabled: bool = True
    """Re-rank the untried candidates by this scene's outcomes."""
    neighbours: int = 8
    """Tried hotspots each candidate is compared with (the most similar)."""
    temperature: float = 0.05
    """Similarity scale: a try whose cosine similarity is this much below 1 counts e⁻¹ of an identical one."""
    prior_weight: float = 1.0
    """Weight of the candidate's own score against its neighbours' outcomes (in identical tries)."""
    min_outcomes: int = 3
    """Re-ranking starts once this many tries have an outcome."""


KEY_DECIMALS = 4
"""A candidate is known by its cloud index and its point rounded to 0.1 mm."""


def _key(h: Hotspot) -> tuple:
    return (h.index, *np.round(h.point, KEY_DECIMALS).tolist())


class OutcomeRanker:
    """Features of candidates (computed once, on demand, by ``embed``: hotspots → (H, D)) and the
    outcomes so far; :meth:`scores` are the adapted scores (module docstring)."""

    def __init__(self, embed: Callable[[list[Hotspot]], np.ndarray] | None, cfg: AdaptConfig = AdaptConfig()):
        self.embed, self.cfg = embed, cfg
        self.features: dict[tuple, np.ndarray] = {}
        self.priors: dict[tuple, float] = {}
        self.tried: list[np.ndarray] = []
        self.moved: list[float] = []

    @property
    def active(self) -> bool:
        return self.embed is not None and self.cfg.enabled and len(self.moved) >= self.cfg.min_outcomes

    def _features(self, hotspots: list[Hotspot]) -> np.ndarray:
        missing = [h for h in hotspots if _key(h) not in self.features]
        if missing:
            self.remember(missing, self.embed(missing))
        return np.array([self.features[_key(h)] for h in hotspots]).reshape(len(hotspots), -1)

    def remember(self, hotspots: list[Hotspot], features: np.ndarray) -> None:
        """Keep ``features`` (H, D) of ``hotspots``, L2-normalised: from ``embed``, or computed
        elsewhere (the verifier's own pass) so that they are not embedded again."""
        if self.embed is None or not len(hotspots):
            return
        f = np.asarray(features, np.float64)
        f /= np.maximum(np.linalg.norm(f, axis=1, keepdims=True), 1e-12)
        self.features.update({_key(h): v for h, v in zip(hotspots, f)})

    def observe(self, h: Hotspot, moved: bool) -> None:
        """Record the outcome of trying ``h``."""
        if self.embed is None or not self.cfg.enabled:
            return
        self.tried.append(self._features([h])[0])
        self.moved.append(float(moved))

    def scores(self, hotspots: list[Hotspot]) -> np.ndarray:
        """(H,) adapted scores of ``hotspots`` (their own scores until :attr:`active`)."""
        prior = np.array([self.priors.setdefault(_key(h), h.score) for h in hotspots], np.float64)
        if not self.active or not hotspots:
            return prior
        cfg = self.cfg
        sim = self._features(hotspots) @ np.array(self.tried).T
        k = min(cfg.neighbours, sim.shape[1])
        near = np.argpartition(-sim, k - 1, axis=1)[:, :k]
        w = np.exp((np.take_along_axis(sim, near, 1) - 1.0) / cfg.temperature)
        votes = (w * np.asarray(self.moved)[near]).sum(axis=1)
        return (cfg.prior_weight * prior + votes) / (cfg.prior_weight + w.sum(axis=1))

    def rescored(self, hotspots: list[Hotspot]) -> list[Hotspot]:
        """``hotspots`` carrying their adapted scores, best first (stable; unchanged until :attr:`active`)."""
        from dataclasses import replace

        if not self.active:
            return list(hotspots)
        s = self.scores(hotspots)
        return [replace(hotspots[i], score=float(s[i])) for i in np.argsort(-s, kind="stable")]
