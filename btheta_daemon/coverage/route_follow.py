"""Driving a recorded way again on odometry that has drifted since (beyond the paper):
where the way bumps, the boundary follower takes the robot a little way along the obstacle
and the way goes on from its point nearest to there.

The gap sweep's ways into a room the robot only circled run through passages the boundary
follow squeezed through, some barely wider than the robot. Driven again a few centimetres
off (the odometry has drifted since), such a way bumps in the passage; going back the way
it came would leave the room unswept. The follower got through the passage the first time
by keeping the obstacle on one side, and it does so again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from btheta_daemon.coverage.actions import Bumped, MotionKind
from btheta_daemon.coverage.boundary import BoundaryFollower
from btheta_daemon.coverage.boundary_mode import BoundaryMode
from btheta_daemon.coverage.robot import Behaviour, Robot

Point = tuple[float, float]

# Takeovers in a row that get the robot less than PROGRESS_DIAMETERS further along the
# way before it is given up (a long way may bump many times, each a little further on).
STALLED_TAKEOVERS = 3
PROGRESS_DIAMETERS = 0.5
# The follower drives this many diameters along the obstacle before it hands back: past
# the spot that bumped (a door jamb, a table leg) but not yet off where the way goes.
HANDBACK_DIAMETERS = 1.0
# The stretch of way past the bump (diameters) whose points the robot may rejoin at: a way
# can pass the same place twice (round a room), and only the next pass is meant.
WINDOW_DIAMETERS = 4.0
# A robot the follower leaves this many diameters from the way's end has arrived.
ARRIVED_DIAMETERS = 1.0
# The point on the way ahead that decides which way round a head-on bump is followed.
AHEAD_DIAMETERS = 1.0


@dataclass(frozen=True, slots=True)
class WayIn:
    """A way from an anchor cell onto a patch: its points, its length (metres), and the
    side the obstacle is on along it when it runs along a closed loop (else None)."""

    length: float
    points: list[tuple[float, float]]
    side: BoundaryMode | None = None

    def back(self, home: tuple[float, float]) -> WayIn:
        """The same way driven back to home (the obstacle then on the other side)."""
        side = None if self.side is None else other_side(self.side)
        return WayIn(self.length, [*self.points[::-1][1:], home], side)


def other_side(mode: BoundaryMode) -> BoundaryMode:
    """The mirror mode: the obstacle on the other side."""
    return "rdbm" if mode == "ldbm" else "ldbm"


def follow_route(robot: Robot, route: list[Point], kind: MotionKind,
                 side: BoundaryMode | None = None) -> Behaviour[bool]:
    """Drive along route (from where the robot is); past each bump with the boundary
    follower, keeping the obstacle on the side that bumped (on a head-on bump: `side`,
    the side it was on when the route was followed, when known). True when the robot
    reached the route's end."""
    if not route:
        return True
    whole = _arc(route)
    at = 0
    mode: BoundaryMode | None = None
    stalls = 0
    while stalls <= STALLED_TAKEOVERS:
        start = robot.xy
        rest = route[at:]
        obs = yield from robot.follow(rest, kind)
        if not isinstance(obs, Bumped):
            return True
        if robot.params.algorithm == "ba":
            return False  # BA* has no boundary mode to take over with
        arc = _arc([start, *rest])
        bump = float(min(obs.travelled, arc[-1]))
        # A side bump says which side the obstacle is on; a head-on one keeps the side
        # the way was followed with, else the side the last takeover went round with.
        mode = _mode(obs, [start, *rest], arc, bump, robot.params.diameter,
                     side if side is not None else mode)
        rejoin = yield from _past(robot, obs, [start, *rest], arc, bump, mode)
        if math.dist(robot.xy, route[-1]) <= ARRIVED_DIAMETERS * robot.params.diameter:
            # Close to its end is as good: the end may lie where drifted odometry has a
            # wall now, and whatever comes next starts from where the robot is.
            return True
        if rejoin is None:
            return False
        # rejoin indexes [start, *rest]: the route's point at + rejoin - 1.
        ahead = at + max(rejoin - 1, 0)
        gained = whole[ahead] - whole[at]
        stalls = 0 if gained >= PROGRESS_DIAMETERS * robot.params.diameter else stalls + 1
        at = ahead
    return False


def rest_after(start: Point, route: list[Point], travelled: float) -> list[Point]:
    """The route's points beyond `travelled` metres along it from start."""
    arc = _arc([start, *route])
    after = int(np.searchsorted(arc, travelled, side="right")) - 1
    return route[min(max(after, 0), len(route) - 1):]


def _past(robot: Robot, bump: Bumped, way: list[Point], arc: np.ndarray, at: float,
          mode: BoundaryMode) -> Behaviour[int | None]:
    """Follow the bumped obstacle for HANDBACK_DIAMETERS; the index of the way's point
    past the bump to go on from, or None when the follower gave up first."""
    d = robot.params.diameter
    lo = max(min(int(np.searchsorted(arc, at, side="right")), len(way) - 1), 1)
    hi = max(int(np.searchsorted(arc, at + WINDOW_DIAMETERS * d, side="right")), lo + 1)
    run = BoundaryFollower(robot, mode, bump).run()
    travelled = 0.0
    try:
        action = next(run)
        while travelled < HANDBACK_DIAMETERS * d:
            before = robot.xy
            action = run.send((yield action))
            travelled += math.dist(before, robot.xy)
    except StopIteration:
        return None
    run.close()
    return lo + _rejoin(np.asarray(way[lo - 1:hi], dtype=float), robot.xy)


def _rejoin(window: np.ndarray, here: Point) -> int:
    """The point of the window (after its first, which only gives the first one's
    direction) nearest to here among those still ahead of it along the way; the last one
    when the robot is past them all. Its index in the window less one."""
    x, y = here
    direction = window[1:] - window[:-1]
    to = window[1:] - np.asarray([x, y])
    ahead = np.flatnonzero(np.einsum("ij,ij->i", to, direction) > 0.0)
    if ahead.size == 0:
        return len(window) - 2
    return int(ahead[np.argmin(np.hypot(to[ahead, 0], to[ahead, 1]))])


def _mode(bump: Bumped, way: list[Point], arc: np.ndarray, at: float, d: float,
          last: BoundaryMode | None) -> BoundaryMode:
    """Keep a side contact on its side. A head-on one keeps the side of the last
    takeover, else goes round on the side away from the way ahead (the follower turns
    towards where the way goes)."""
    if bump.side == "left":
        return "ldbm"
    if bump.side == "right":
        return "rdbm"
    if last is not None:
        return last
    k = min(int(np.searchsorted(arc, at + AHEAD_DIAMETERS * d)), len(way) - 1)
    ax, ay = way[k][0] - bump.pose.x, way[k][1] - bump.pose.y
    cross = math.cos(bump.pose.theta) * ay - math.sin(bump.pose.theta) * ax
    # The way ahead to the left: turn left, the obstacle then on the right.
    return "rdbm" if cross > 0.0 else "ldbm"


def _arc(points: list[Point]) -> np.ndarray:
    """Distance along the polyline to each of its points."""
    return np.concatenate([[0.0], np.cumsum([math.dist(a, b) for a, b in pairwise(points)])])
