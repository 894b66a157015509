"""Small in-memory workspaces and a driver that runs one behaviour on the ideal executor."""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass

import numpy as np

from btheta_daemon.coverage.actions import Action, Advance, Bumped, FollowPath, Observation
from btheta_daemon.coverage.boundary import BoundaryFollower, BoundaryMode
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Robot
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import IdealExecutor
from btheta_daemon.sim.world import WorldMap

RADIUS = 0.17
RES = 0.02

Box = tuple[float, float, float, float]  # x0, y0, x1, y1 in metres
Disc = tuple[float, float, float]  # cx, cy, radius in metres


def room(width: float, height: float, boxes: Sequence[Box] = (), discs: Sequence[Disc] = (),
         res: float = RES) -> WorldMap:
    """A closed room of the given inner size (one-pixel walls) with obstacles inside."""
    nx, ny = round(width / res) + 2, round(height / res) + 2
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    xs = (np.arange(nx) + 0.5) * res
    ys = (np.arange(ny) + 0.5) * res
    px, py = np.meshgrid(xs, ys)
    for x0, y0, x1, y1 in boxes:
        occ |= (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
    for cx, cy, r in discs:
        occ |= np.hypot(px - cx, py - cy) <= r
    return WorldMap(occupied=occ, resolution=res, name="test-room")


@dataclass
class FollowRun:
    closed: bool
    executor: IdealExecutor
    robot: Robot
    follower: BoundaryFollower
    actions: list[tuple[Action, Observation]]


def follow_boundary(world: WorldMap, start: Pose, mode: BoundaryMode,
                    params: PlannerParams | None = None, max_actions: int = 20_000
                    ) -> FollowRun:
    """Drive from start along its heading until a bump, then run one boundary loop."""
    params = params or PlannerParams(diameter=2 * RADIUS)
    executor = IdealExecutor(world, start, params.radius)
    robot = Robot(params, 0)
    obs = executor.execute(Advance(10.0, "boustrophedon"))
    assert isinstance(obs, Bumped)
    robot.pose = obs.pose
    follower = BoundaryFollower(robot, mode, obs)
    gen: Generator[Action, Observation, bool] = follower.run()
    actions: list[tuple[Action, Observation]] = []
    action = next(gen)
    closed: bool | None = None
    try:
        for _ in range(max_actions):
            obs = executor.execute(action)
            actions.append((action, obs))
            action = gen.send(obs)
    except StopIteration as stop:
        closed = bool(stop.value)
    if closed is None:
        raise AssertionError("boundary loop did not end")
    if closed and follower.home:
        # Back to the switch point, as the planner's follow_boundary drives it.
        executor.execute(FollowPath(tuple(follower.home), "boundary"))
    return FollowRun(closed, executor, robot, follower, actions)


def side_of(heading: float, origin: tuple[float, float], point: tuple[float, float]) -> float:
    """> 0 when point lies to the left of a robot at origin facing heading."""
    return math.cos(heading) * (point[1] - origin[1]) - math.sin(heading) * (point[0] - origin[0])
