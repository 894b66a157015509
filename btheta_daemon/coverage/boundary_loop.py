"""When a boundary follow has come round: passing its switch point, or an earlier point of
its own path, again the same way (section 3.2.1: "the algorithm terminates when the robot
arrives at the position at which it has switched")."""

from __future__ import annotations

import math

from btheta_daemon.pose import wrap_angle

Point = tuple[float, float]

# The loop closes when the robot passes within this many radii of its switch point...
CLOSE_RADII = 0.5
# ...after having been at least this many radii away from it. An earlier point of the path
# closes a cycle when at least MIN_CYCLE_RADII of travel lie between.
MIN_CYCLE_RADII = 12.0
AWAY_RADII = 2.0
# Passing a point again counts as the same way when the headings differ by at most this
# (radians): a right angle would also take the robot rounding a corner of a passage whose
# far side lies within CLOSE_RADII of its path for a loop closing.
SAME_WAY = math.radians(60.0)
# Closing on an earlier point also needs the robot to have come the same way for this many
# radii: its position that far back lies within CLOSE_RADII of the earlier path's position
# that far before the point. Passing close to a point across a pinch in a passage (the
# path of an earlier visit from the other side, a few cm off) is no loop.
BACK_RADII = 0.5


class LoopWatch:
    """Watches the follower's path (a list it appends to) for the loop closing."""

    def __init__(self, start: Point, radius: float, path: list[Point]) -> None:
        self.start = start
        self.r = radius
        self.path = path
        self.away = False
        # Index into path where the closed cycle begins (0: at the switch point).
        self.cycle_start = 0
        # Heading of the first drive that moved from the switch point.
        self._start_heading: float | None = None
        self._grid: dict[tuple[int, int], list[tuple[int, float, float]]] = {}

    def closed(self, before: Point, here: Point, travelled: float) -> bool:
        """True when the drive before -> here (the path's last point) passed the switch
        point again, or any earlier point of the path in the same direction (the robot has
        come round a loop that does not run through the switch point, e.g. after turning
        out of a dead end); travelled is the follow's travel so far."""
        r = self.r
        if here == before:
            # A probe that did not move passes nothing new, and has no heading to match
            # (atan2(0, 0) would claim east and close on any earlier point heading east).
            return False
        heading = math.atan2(here[1] - before[1], here[0] - before[0])
        if self._start_heading is None:
            self._start_heading = heading
        if math.dist(here, self.start) >= AWAY_RADII * r:
            self.away = True
        # Passing the switch point the other way is the far wall of a passage the robot
        # went through (narrower than CLOSE_RADII beside the path), not the loop closing.
        same_way = abs(wrap_angle(heading - self._start_heading)) <= SAME_WAY
        if self.away and same_way and point_segment_distance(
                self.start, before, here) <= CLOSE_RADII * r:
            self.cycle_start = 0
            return True
        hit = self._earlier_point(before, here, heading, travelled)
        self._index_point(here, heading, travelled)
        if hit is not None:
            self.cycle_start = hit
            return True
        return False

    def _index_point(self, point: Point, heading: float, travelled: float) -> None:
        key = (math.floor(point[0] / self.r), math.floor(point[1] / self.r))
        self._grid.setdefault(key, []).append((len(self.path) - 1, travelled, heading))

    def _earlier_point(self, a: Point, b: Point, heading: float, travelled: float
                       ) -> int | None:
        """The index of an earlier path point (at least MIN_CYCLE_RADII behind) that the
        segment a-b passes within CLOSE_RADII of while heading the same way."""
        r = self.r
        lo_x, hi_x = math.floor(min(a[0], b[0]) / r) - 1, math.floor(max(a[0], b[0]) / r) + 1
        lo_y, hi_y = math.floor(min(a[1], b[1]) / r) - 1, math.floor(max(a[1], b[1]) / r) + 1
        best: int | None = None
        for gx in range(lo_x, hi_x + 1):
            for gy in range(lo_y, hi_y + 1):
                for index, at, h in self._grid.get((gx, gy), ()):
                    if travelled - at < MIN_CYCLE_RADII * r:
                        continue
                    if abs(wrap_angle(h - heading)) > SAME_WAY:
                        continue
                    if point_segment_distance(self.path[index], a, b) <= CLOSE_RADII * r and (
                            best is None or index < best) and self._came_along(index):
                        best = index
        return best

    def _came_along(self, index: int) -> bool:
        """Whether the robot's path BACK_RADII back lies near the earlier path as far
        before index."""
        back = BACK_RADII * self.r
        here = _back_along(self.path, len(self.path) - 1, back)
        there = _back_along(self.path, index, back)
        return math.dist(here, there) <= CLOSE_RADII * self.r


def _back_along(path: list[Point], index: int, length: float) -> Point:
    """The point of the path `length` of travel before path[index] (its first point if
    the path is shorter)."""
    left = length
    for k in range(index, 0, -1):
        a, b = path[k - 1], path[k]
        seg = math.dist(a, b)
        if seg >= left:
            u = left / seg if seg > 0.0 else 0.0
            return (b[0] + u * (a[0] - b[0]), b[1] + u * (a[1] - b[1]))
        left -= seg
    return path[0]


def point_segment_distance(p: Point, a: Point, b: Point) -> float:
    ax, ay = b[0] - a[0], b[1] - a[1]
    length2 = ax * ax + ay * ay
    if length2 == 0.0:
        return math.dist(p, a)
    u = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / length2))
    return math.dist(p, (a[0] + u * ax, a[1] + u * ay))
