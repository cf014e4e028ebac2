"""The interaction loop: pull hotspots, keep what moved, refine each part's joint until it settles.

For each hotspot from the queue (:mod:`~houseditto.pipeline.loop.queue`) not on a part already found
(:class:`~houseditto.pipeline.loop.partbook.PartBook`): try it
(:func:`~houseditto.pipeline.loop.trial.try_hotspot`); a success is estimated and refined
(:mod:`~houseditto.pipeline.loop.refine`) into a part (:func:`~houseditto.pipeline.loop.rounds.part_from_rounds`),
filed as new or merged into the one it is. The scene is reset to its scanned state after every
hotspot. The loop stops when the queue is empty, after ``max_hotspots_tried`` tries, or after
``patience`` tries in a row found no new part; the log says which.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.loop.partbook import PartBook
from houseditto.pipeline.loop.queue import HotspotQueue
from houseditto.pipeline.loop.refine import refine
from houseditto.pipeline.loop.rounds import estimate_round, part_from_rounds
from houseditto.pipeline.loop.trial import TrialStatus, try_hotspot
from houseditto.pipeline.scene_model import DiscoveredPart
from houseditto.robot import Robot


class StopReason(StrEnum):
    EXHAUSTED = "every hotspot handled"
    BUDGET = "max_hotspots_tried reached"
    PATIENCE = "patience: no new part in a row of tries"


@dataclass
class ExploreLog:
    """Counts of what happened; ``new_part_at`` lists the tried-hotspot count at each new part."""

    tried: int = 0
    succeeded: int = 0
    skipped_on_part: int = 0
    deferred: int = 0
    no_room: int = 0
    merged: int = 0
    pulls: int = 0
    new_part_at: list = field(default_factory=list)
    stop_reason: StopReason = StopReason.EXHAUSTED

    @property
    def precision(self) -> float:
        """The loop's own hit rate: tried hotspots whose pull moved a part."""
        return self.succeeded / self.tried if self.tried else float("nan")

    def to_dict(self) -> dict:
        return {"hotspots_tried": self.tried, "hotspots_succeeded": self.succeeded,
                "interaction_precision": self.precision, "skipped_on_found_part": self.skipped_on_part,
                "deferred_near_failure": self.deferred, "no_room": self.no_room,
                "merged_into_found_part": self.merged, "pulls": self.pulls,
                "new_part_at_try": self.new_part_at, "stop_reason": str(self.stop_reason),
                "stopped_by_patience": self.stop_reason == StopReason.PATIENCE}


def _stop(log: ExploreLog, cfg: ExploreConfig) -> StopReason | None:
    if cfg.max_hotspots_tried and log.tried >= cfg.max_hotspots_tried:
        return StopReason.BUDGET
    if cfg.patience and log.tried - (log.new_part_at[-1] if log.new_part_at else 0) >= cfg.patience:
        return StopReason.PATIENCE
    return None


def explore_part(robot: Robot, estimator, h: Hotspot, cfg: ExploreConfig, part_id: int,
                 log: ExploreLog) -> DiscoveredPart | None:
    """Try ``h``; on success the part it moved, estimated and refined (counts go to ``log``)."""
    outcome = try_hotspot(robot, h, cfg)
    log.pulls += outcome.pulls
    log.no_room += outcome.status == TrialStatus.NO_ROOM
    if outcome.status != TrialStatus.MOVED:
        return None
    log.succeeded += 1
    first = estimate_round(estimator, outcome.interaction, h.point, h.normal, outcome.direction)
    rounds, at_limit = refine(robot, estimator, first, h.normal, cfg)
    return part_from_rounds(rounds, part_id, cfg, at_limit)


def explore_hotspots(robot: Robot, hotspots: list[Hotspot], estimator, cfg: ExploreConfig,
                     progress: bool = False) -> tuple[list[DiscoveredPart], ExploreLog]:
    """Run the interaction loop (module docstring) over ``hotspots`` (best first)."""
    from tqdm import tqdm

    queue, book, log = HotspotQueue(hotspots, cfg), PartBook(cfg), ExploreLog()
    bar = tqdm(total=len(hotspots), desc="interact", unit="hotspot", disable=not progress)
    while (h := queue.pop()) is not None:
        bar.update()
        if (reason := _stop(log, cfg)) is not None:
            log.stop_reason = reason
            break
        if book.covers(h.point):
            log.skipped_on_part += 1
            continue
        log.tried += 1
        part = explore_part(robot, estimator, h, cfg, len(book.parts), log)
        if part is None:
            queue.failed(h)
        elif book.add(part):
            log.new_part_at.append(log.tried)
        else:
            log.merged += 1
        robot.reset()
        bar.set_postfix(tried=log.tried, parts=len(book.parts), skipped=log.skipped_on_part)
    bar.close()
    log.deferred = queue.deferred
    parts, merges = book.consolidated()
    log.merged += merges
    return parts, log
