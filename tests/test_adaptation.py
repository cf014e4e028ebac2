"""Test-time adaptation: the scene's own outcomes re-rank the untried hotspots (scripted robot)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop import ExploreConfig, explore_hotspots
from houseditto.pipeline.loop.adaptation import AdaptConfig, OutcomeRanker
from houseditto.pipeline.loop.queue import HotspotQueue
from scripted_scene import GeometricEstimator, ScriptedRobot
from scripted_scene import scripted_hotspot as _hotspot

WALL_LOOK, DOOR_LOOK = np.array([1.0, 0.0]), np.array([0.5, np.sqrt(3) / 2])  # 60° apart


def _looks(hotspots):
    """A stand-in for the verifier's features: the wall's points look alike, the door's otherwise."""
    return np.array([WALL_LOOK if h.point[0] < 0.01 else DOOR_LOOK for h in hotspots])


def _scene():
    """Ten high-scored wall hotspots above the door, then the door's, scored lowest."""
    wall = [_hotspot(-0.5 + 0.2 * k, 1.0, 0.9 - 0.01 * k, x=0.0) for k in range(10)]
    return [*wall, _hotspot(0.3, 0.5, 0.3)]


CFG = ExploreConfig(refine_rounds=1, spread_cell_m=0.0, defer_near_failure_m=0.0, patience=0)


def test_failures_sink_what_looks_like_them_and_the_door_comes_fourth_not_last():
    _, plain = explore_hotspots(ScriptedRobot(), _scene(), GeometricEstimator(), CFG)
    parts, adapted = explore_hotspots(ScriptedRobot(), _scene(), GeometricEstimator(), CFG,
                                      ranker=OutcomeRanker(_looks, AdaptConfig(min_outcomes=3)))
    assert plain.new_part_at == [11]
    assert len(parts) == 1 and adapted.new_part_at == [4]  # three wall failures, then the door


def test_the_ranker_keeps_priors_until_it_has_outcomes_and_without_features():
    hs = _scene()
    ranker = OutcomeRanker(_looks, AdaptConfig(min_outcomes=2))
    assert np.allclose(ranker.scores(hs), [h.score for h in hs])
    ranker.observe(hs[0], False)
    assert not ranker.active and ranker.rescored(hs) == hs
    ranker.observe(hs[1], False)
    s = ranker.scores(hs)
    assert ranker.active and abs(s[-1] - hs[-1].score) < 1e-3  # the door looks like no try: its own score
    assert np.all(s[:10] < 0.9 / 3 + 1e-9)  # each wall hotspot: its score against two identical failures
    featureless = OutcomeRanker(None)
    for h in hs:
        featureless.observe(h, False)
    assert not featureless.active and np.allclose(featureless.scores(hs), [h.score for h in hs])


def test_a_success_lifts_its_look_alikes_and_rescoring_keeps_the_first_scores_as_priors():
    doors = [_hotspot(0.1 * k, 0.5, 0.2) for k in range(1, 4)]
    walls = [_hotspot(1.0, 0.2 * k, 0.5, x=0.0) for k in range(1, 4)]
    ranker = OutcomeRanker(_looks, AdaptConfig(min_outcomes=1))
    ranker.observe(doors[0], True)
    once = ranker.rescored(doors[1:] + walls)
    assert [h.point[0] > 0.01 for h in once[:2]] == [True, True]  # the door's look-alikes first now
    assert np.allclose(ranker.scores(once), ranker.scores(doors[1:] + walls)[np.argsort(
        -ranker.scores(doors[1:] + walls), kind="stable")])  # adapted scores are not compounded


def test_the_queue_reorders_only_an_active_ranker():
    hs = _scene()
    queue = HotspotQueue(hs, CFG)
    ranker = OutcomeRanker(_looks, AdaptConfig(min_outcomes=1))
    queue.rerank(ranker)
    assert list(queue.fresh) == hs
    for _ in range(2):
        ranker.observe(queue.pop(), False)
        queue.rerank(ranker)
    assert queue.pop().point[0] > 0.01  # the door, now that two wall hotspots failed (0.3 > 0.88 / 3)
    assert isinstance(queue.pop(), Hotspot)


def test_adaptation_is_a_documented_loop_setting():
    cfg = replace(ExploreConfig(), adapt=AdaptConfig(enabled=False))
    ranker = OutcomeRanker(_looks, cfg.adapt)
    ranker.observe(_scene()[0], False)
    assert not ranker.active and ExploreConfig().adapt.enabled
