"""What the planner knows about its robot, and the motion steps every behaviour uses.

Behaviours (boustrophedon, boundary, backtracking) are generators: they yield an Action and
are sent the Observation that answers it, so each reads as the flowchart it implements.
The robot's pose is only ever what the observations report.
"""

from __future__ import annotations

import math
import random
from collections.abc import Generator
from itertools import pairwise
from typing import TypeVar

from btheta_daemon.coverage.actions import (
    Action,
    Advance,
    Bumped,
    Completed,
    FollowPath,
    MotionKind,
    Observation,
    Rotate,
)
from btheta_daemon.coverage.boundary_loop import point_segment_distance
from btheta_daemon.coverage.boundary_mode import BoundaryMode
from btheta_daemon.coverage.model_b import ModelB
from btheta_daemon.coverage.model_m import Cell, ModelM
from btheta_daemon.coverage.params import PlannerParams, StatsAccumulator
from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.pose import Pose, wrap_angle

T = TypeVar("T")
Behaviour = Generator[Action, Observation, T]

# A turn smaller than this (radians) is not worth a Rotate: odometry cannot do better.
MIN_TURN = 1e-9
# A drive shorter than this (metres) is skipped: it moves nothing.
MIN_DRIVE = 1e-9
# Consecutive boundary drives are swept into the record as one straight stretch while every
# point of them lies within this (metres) of it: the follower's steps of ~1.5 cm each cost a
# raster sweep otherwise, and a millimetre is far below the record's cells (d / 10).
SWEEP_CHORD_TOLERANCE = 2e-3
# The most boundary drives one such stretch holds (bounds the work of checking it).
SWEEP_CHORD_POINTS = 32
# Where a bump's contact is taken to lie, off the heading (radians): the middle of the arc
# the bumper closes for (front: within 15 degrees of the heading; left and right: from there
# to a right angle).
CONTACT_OFFSETS = {"front": 0.0, "left": math.radians(52.5), "right": -math.radians(52.5)}


class PlanningAborted(Exception):  # noqa: N818 - control flow, never leaves the planner
    """Raised inside the behaviours when the action cap is reached."""


class Robot:
    """The planner's memory (models M and B, stats, RNG) and its view of the pose."""

    def __init__(self, params: PlannerParams, seed: int) -> None:
        self.params = params
        self.rng = random.Random(seed)
        self.m = ModelM(params.diameter)
        self.b = ModelB(params.radius)
        self.stats = StatsAccumulator()
        self.pose = Pose(0.0, 0.0, 0.0)
        # Where the boundary mode swept, as (x0, y0, x1, y1) segments (planner frame).
        self.boundary_segments: list[tuple[float, float, float, float]] = []
        self._swept = SweptMap(params.diameter)
        # Boundary drives not yet swept into the record: the stretch's start and its points.
        self._pending: list[tuple[float, float]] = []
        # Whether any motion has been swept yet (the disc at the start is swept by the first).
        self._swept_any = False
        self.last_from: tuple[float, float] | None = None
        # Positions driven through since the robot last stood on a cell centre of M.
        self.trail: list[tuple[float, float]] = [(0.0, 0.0)]
        # Closed boundary loops: the centre path and the mode it was followed in.
        self.loops: list[tuple[list[tuple[float, float]], BoundaryMode]] = []
        # Every boundary follow's whole centre path from its switch point (swept free, so
        # a way the robot can drive again in either direction).
        self.boundary_paths: list[list[tuple[float, float]]] = []
        # Where the bumper touched something (planner frame), estimated from its side, and
        # the direction from the centre to it (radians).
        self.contacts: list[tuple[float, float, float]] = []

    @property
    def swept(self) -> SweptMap:
        """Where the robot's disc has swept (all motions so far)."""
        self._flush()
        return self._swept

    def _flush(self) -> None:
        pending = self._pending
        if len(pending) >= 2:
            a, b = pending[0], pending[-1]
            self._swept.sweep(a[0], a[1], b[0], b[1])
        self._pending = []

    def _sweep(self, a: tuple[float, float], b: tuple[float, float], kind: MotionKind) -> None:
        """Record the disc's sweep from a to b; boundary drives in a row are merged into
        straight stretches (within SWEEP_CHORD_TOLERANCE)."""
        pending = self._pending
        if kind != "boundary":
            self._flush()
            self._swept.sweep(a[0], a[1], b[0], b[1])
            return
        if not pending or pending[-1] != a:
            self._flush()
            self._pending = [a, b]
            return
        start = pending[0]
        if len(pending) < SWEEP_CHORD_POINTS and all(
                point_segment_distance(p, start, b) <= SWEEP_CHORD_TOLERANCE
                for p in pending[1:]):
            pending.append(b)
            return
        self._flush()
        self._pending = [a, b]

    @property
    def xy(self) -> tuple[float, float]:
        return (self.pose.x, self.pose.y)

    def cell(self) -> Cell:
        return self.m.cell_at(self.pose.x, self.pose.y)

    def _count(self) -> None:
        self.stats.actions += 1
        if self.stats.actions >= self.params.max_actions:
            self.stats.truncated = True
            raise PlanningAborted

    def _record(self, before: Pose, obs: Observation, kind: MotionKind,
                points: list[tuple[float, float]] | None = None) -> None:
        self.pose = obs.pose
        path = [(before.x, before.y), *(points or [])]
        if isinstance(obs, Bumped):
            length = obs.travelled
            path = _cut(path, length)
            toward = obs.pose.theta + CONTACT_OFFSETS[obs.side]
            r = self.params.radius
            self.contacts.append((obs.pose.x + r * math.cos(toward),
                                  obs.pose.y + r * math.sin(toward), toward))
        else:
            length = sum(math.dist(a, b) for a, b in pairwise(path)) if points else \
                before.distance_to(obs.pose)
        if points is None:
            path.append((obs.pose.x, obs.pose.y))
        self.stats.path_length[kind] += length
        if length > 0.0:
            # The start of the last motion that moved: driving back to it is always free.
            self.last_from = path[-2] if len(path) >= 2 else (before.x, before.y)
        self._extend_trail(path)
        for a, b in pairwise(path):
            if a == b and self._swept_any:
                # A probe that did not move: the motion that brought the disc here swept it.
                continue
            self._swept_any = True
            self._sweep(a, b, kind)
            if kind == "boundary":
                self.boundary_segments.append((a[0], a[1], b[0], b[1]))

    def _extend_trail(self, path: list[tuple[float, float]]) -> None:
        """Keep the way back to the last cell centre of M the robot stood on."""
        here = self.xy
        cell = self.m.cell_at(*here)
        if cell in self.m.covered and math.dist(self.m.centre(cell), here) <= 1e-6:
            self.trail = [here]
        else:
            self.trail.extend(path[1:] if len(path) > 1 else [here])
            if math.dist(self.trail[-1], here) > 1e-9:
                self.trail.append(here)

    def rotate(self, heading: float, kind: MotionKind) -> Behaviour[None]:
        """Turn in place to heading unless the robot already points there."""
        heading = wrap_angle(heading)
        if abs(wrap_angle(heading - self.pose.theta)) <= MIN_TURN:
            return
        self._count()
        obs = yield Rotate(heading, kind)
        self.pose = obs.pose

    def drive(self, heading: float, distance: float, kind: MotionKind) -> Behaviour[Observation]:
        """Turn to heading, then drive distance; returns the Advance's observation."""
        yield from self.rotate(heading, kind)
        if distance <= MIN_DRIVE:
            return Completed(self.pose)
        self._count()
        before = self.pose
        obs = yield Advance(distance, kind)
        self._record(before, obs, kind)
        return obs

    def drive_to(self, point: tuple[float, float], kind: MotionKind) -> Behaviour[Observation]:
        """Drive straight to a planner-frame point (rotate-then-advance, eqs. 12-13)."""
        dx, dy = point[0] - self.pose.x, point[1] - self.pose.y
        distance = math.hypot(dx, dy)
        if distance <= MIN_DRIVE:
            return Completed(self.pose)
        return (yield from self.drive(math.atan2(dy, dx), distance, kind))

    def follow(self, points: list[tuple[float, float]], kind: MotionKind) -> Behaviour[Observation]:
        """Drive along a polyline with one FollowPath action."""
        if not points:
            return Completed(self.pose)
        self._count()
        before = self.pose
        obs = yield FollowPath(tuple(points), kind)
        self._record(before, obs, kind, points)
        return obs


def _cut(path: list[tuple[float, float]], length: float) -> list[tuple[float, float]]:
    """The polyline's first `length` metres (its first point alone when length is 0)."""
    out = [path[0]]
    left = length
    for a, b in pairwise(path):
        seg = math.dist(a, b)
        if seg >= left:
            if seg > 0.0 and left > 0.0:
                u = left / seg
                out.append((a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])))
            return out
        out.append(b)
        left -= seg
    return out
