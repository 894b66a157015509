"""One boundary follow, stopped as soon as it runs along a boundary an earlier follow covered.

Beyond the follower's own loop test: a follow that passes through a gap onto a boundary
followed before (typically the workspace's outer wall) would go all the way round that
boundary again until its own path closes. Section 3.2.1 has the robot use model B to
recognise covered boundary positions; here a follow ends once it has driven
KNOWN_RUN_DIAMETERS along an earlier follow's path with the obstacle on the same side
(the same boundary, not the far wall of a narrow passage, whose centre path can lie on the
same line). The robot then goes back along its own path, which its disc swept free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from btheta_daemon.coverage.boundary import BoundaryFollower
from btheta_daemon.coverage.robot import Behaviour, Robot
from btheta_daemon.coverage.route_follow import follow_route, other_side
from btheta_daemon.coverage.swept_route import way_back
from btheta_daemon.pose import wrap_angle

# A follow stops after this much travel (diameters) in a row along an earlier follow's path.
# Two diameters: a glance off an old path at a corner is shorter, a run along it is longer.
KNOWN_RUN_DIAMETERS = 2.0
# A centre within this many radii of an earlier follow's centre is on that follow's path:
# points lie every radius or closer along a path, and both paths keep a radius off the wall.
KNOWN_PATH_RADII = 0.6
# A point within this many radii of a followed centre path, on its obstacle side, is beyond
# the boundary (a neighbour cell's centre lies within a diameter and a half of the path).
BEYOND_RADII = 1.5
# The obstacle lies on the same side when the directions to it differ by at most this.
SAME_SIDE = math.radians(45.0)


@dataclass(slots=True)
class BoundaryMemory:
    """Centres of earlier follows with the direction of the obstacle there, hashed."""

    radius: float
    _grid: dict[tuple[int, int], list[tuple[float, float, float, int]]] = field(
        default_factory=dict)

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return (math.floor(x / self.radius), math.floor(y / self.radius))

    def add(self, x: float, y: float, wall: float, follow: int) -> None:
        self._grid.setdefault(self._key(x, y), []).append((x, y, wall, follow))

    def known(self, x: float, y: float, wall: float, follow: int) -> bool:
        """Whether another follow passed within KNOWN_PATH_RADII with the wall this side."""
        kx, ky = self._key(x, y)
        reach = KNOWN_PATH_RADII * self.radius
        for gx in (kx - 1, kx, kx + 1):
            for gy in (ky - 1, ky, ky + 1):
                for px, py, pw, pf in self._grid.get((gx, gy), ()):
                    if pf != follow and math.hypot(px - x, py - y) <= reach and abs(
                            wrap_angle(pw - wall)) <= SAME_SIDE:
                        return True
        return False

    def beyond(self, x: float, y: float, facing: float | None = None) -> bool:
        """Whether the point lies on the obstacle side of a followed boundary, within
        BEYOND_RADII of a centre of its path: a cell centred there is out of reach (the
        centre path is where the disc touched), even where no loop closed to say so. With
        facing (radians), only where the wall lay within SAME_SIDE of that direction."""
        kx, ky = self._key(x, y)
        reach = BEYOND_RADII * self.radius
        for gx in range(kx - 2, kx + 3):
            for gy in range(ky - 2, ky + 3):
                for px, py, pw, _ in self._grid.get((gx, gy), ()):
                    dx, dy = x - px, y - py
                    if dx * dx + dy * dy <= reach * reach and (
                            dx * math.cos(pw) + dy * math.sin(pw)) > 0.0 and (
                            facing is None or abs(wrap_angle(pw - facing)) <= SAME_SIDE):
                        return True
        return False


def follow_boundary(robot: Robot, follower: BoundaryFollower, memory: BoundaryMemory,
                    follow: int) -> Behaviour[bool | None]:
    """Run the follower; True when its loop closed, False when it gave up, None when it was
    stopped on a known boundary (the robot is then back at the switch point)."""
    run = follower.run()
    limit = KNOWN_RUN_DIAMETERS * robot.params.diameter
    on_known = 0.0
    try:
        action = next(run)
        while True:
            before = robot.xy
            observation = yield action
            action = run.send(observation)
            x, y = robot.xy
            moved = math.dist(before, (x, y))
            if moved <= 0.0:
                continue
            wall = follower.trace.tangent + follower.sign * math.pi / 2
            if memory.known(x, y, wall, follow):
                on_known += moved
            else:
                on_known = 0.0
            memory.add(x, y, wall, follow)
            if on_known >= limit:
                run.close()
                back = follower.path[::-1]
                if math.dist(back[0], (x, y)) <= 1e-9:
                    back = back[1:]
                # Over floor swept since, where it shortens the way back.
                back = way_back(robot.swept, robot.params.radius, (x, y), back)
                yield from go_back(robot, follower, back)
                return None
    except StopIteration as stop:
        closed: bool = stop.value
    if closed:
        yield from go_back(robot, follower, follower.home)
    return closed


def go_back(robot: Robot, follower: BoundaryFollower, way: list[tuple[float, float]]
            ) -> Behaviour[bool]:
    """Back along the follow's own path (reversed: the obstacle on the other side), past
    any bump: the path is where the disc went, but odometry drifts and a passage the
    follower squeezed through one way can pin the robot driven straight back through it.
    True when the robot got to the way's end."""
    return (yield from follow_route(robot, way, "boundary", other_side(follower.mode)))
