"""Algorithm 2's direction priorities (section 3.2.2) and the models it reads."""

from __future__ import annotations

import math

from btheta_daemon.coverage.actions import Advance, Bumped, Completed, Rotate
from btheta_daemon.coverage.boustrophedon import (
    Mover,
    boustrophedon,
    direction_order,
    next_heading_state,
)
from btheta_daemon.coverage.model_b import ModelB
from btheta_daemon.coverage.model_m import ModelM, direction_heading, step
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Robot
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import IdealExecutor
from tests.coverage.worlds import RADIUS, room

CELL = (5, 5)


def _lane_model() -> ModelM:
    """A robot moving north in column 5, the column to the west already covered."""
    m = ModelM(0.34)
    for j in range(0, 6):
        m.add((5, j))
        m.add((4, j))
    m.add((4, 6))
    return m


def test_keeps_moving_north_while_free() -> None:
    m = _lane_model()
    assert direction_order(m, CELL, "N", "E")[0] == "N"


def test_north_blocked_by_memory_takes_east_side_ne_e_se() -> None:
    m = _lane_model()
    m.add(step(CELL, "N"))  # covered, not an obstacle: the diagonal past it is allowed
    order = direction_order(m, CELL, "N", "W")
    # The west side (NW, W, SW) is covered, so the east side comes first whatever the
    # sweep side was; S is covered (the robot came from there).
    assert order[:3] == ["NE", "E", "SE"]


def test_diagonal_past_a_known_obstacle_is_not_tried() -> None:
    m = _lane_model()
    m.mark_blocked(step(CELL, "N"))
    assert direction_order(m, CELL, "N", "E")[:2] == ["E", "SE"]


def test_moving_south_blocked_takes_se_e_ne() -> None:
    m = ModelM(0.34)
    for j in range(5, 10):
        m.add((5, j))
        m.add((4, j))
    m.add((4, 4))
    m.add(step(CELL, "S"))
    order = direction_order(m, CELL, "S", "E")
    assert order[:3] == ["SE", "E", "NE"]


def test_west_side_when_east_is_done() -> None:
    m = ModelM(0.34)
    for j in range(0, 7):
        m.add((5, j))
        m.add((6, j))
    m.add(step(CELL, "N"))
    order = direction_order(m, CELL, "N", "E")
    assert order[:3] == ["NW", "W", "SW"]


def test_lateral_move_turns_the_lane_round() -> None:
    assert next_heading_state("E", "N", "E") == ("S", "E")
    assert next_heading_state("SW", "S", "E") == ("N", "W")
    assert next_heading_state("S", "N", "E") == ("S", "E")


def test_ending_point_has_no_direction() -> None:
    m = ModelM(0.34)
    m.add(CELL)
    for name in ("E", "NE", "N", "NW", "W", "SW", "S", "SE"):
        m.mark_blocked(step(CELL, name))
    assert direction_order(m, CELL, "N", "E") == []


def test_model_m_grid_is_anchored_at_the_start() -> None:
    m = ModelM(0.34)
    assert m.cell_at(0.0, 0.0) == (0, 0)
    assert m.cell_at(0.169, -0.169) == (0, 0)
    assert m.cell_at(0.171, 0.0) == (1, 0)
    assert m.centre((2, -1)) == (0.68, -0.34)
    assert m.add((1, 1)) and not m.add((1, 1))
    m.mark_blocked((1, 1))
    assert m.is_covered((1, 1)) and not m.has_obstacle((1, 1))
    assert direction_heading("W") > 3.14


def test_model_b_squares_bound_the_robot() -> None:
    b = ModelB(0.17)
    b.add(1.0, 1.0)
    assert b.contains(1.169, 0.831)
    assert not b.contains(1.18, 1.0)
    assert len(b) == 1


def test_a_lane_ending_at_an_inferred_obstacle_drives_on_to_contact() -> None:
    """The cell ahead is known blocked only from a loop (never touched) and the floor
    beyond the lane's end is unswept: the robot drives on until it bumps, then comes back
    to its cell, so no scallop is left between this lane's end and the wall."""
    world = room(1.0, 0.52)
    start = Pose(0.5, 0.2, math.pi / 2)
    executor = IdealExecutor(world, start, RADIUS)
    robot = Robot(PlannerParams(diameter=2 * RADIUS), 0)
    robot.pose = Pose(0.0, 0.0, math.pi / 2)
    robot.m.add((0, 0))
    robot.m.mark_blocked((0, 1))
    mover = Mover(robot, boundary=False)
    gen = boustrophedon(robot, mover, (0, 0))
    action = next(gen)
    assert action == Advance(robot.m.cell_size, "boustrophedon")
    obs = executor.execute(action)
    assert isinstance(obs, Bumped)
    # Contact where the wall is: the centre r short of the north wall (y = 0.54).
    assert math.isclose(obs.travelled, 0.54 - RADIUS - 0.2, abs_tol=1e-6)
    assert (0, 1) in robot.m.touched
    back = gen.send(obs)
    assert isinstance(back, (Rotate, Advance))


def test_an_ending_point_beside_an_open_diagonal_goes_round_by_the_covered_cell() -> None:
    """Every neighbour but NE is blocked, and N holds a touched obstacle, so no direction
    of the lane is left; NE is still reached, through the covered cell to the east."""
    m = ModelM(0.34)
    m.add(CELL)
    for name in ("E", "SE", "S", "SW", "W", "NW"):
        m.add(step(CELL, name))
    m.mark_blocked(step(CELL, "N"), touched=True)
    robot = Robot(PlannerParams(diameter=0.34), 0)
    robot.m = m
    x, y = m.centre(CELL)
    robot.pose = Pose(x, y, math.pi / 2)
    mover = Mover(robot, boundary=False)
    assert direction_order(m, CELL, "N", "E") == []
    gen = boustrophedon(robot, mover, CELL)
    assert next(gen) == Rotate(0.0, "boustrophedon")
    east = gen.send(Completed(Pose(x, y, 0.0)))
    assert isinstance(east, Advance) and math.isclose(east.distance, m.cell_size)
    ex, ey = m.centre(step(CELL, "E"))
    turn = gen.send(Completed(Pose(ex, ey, 0.0)))
    assert isinstance(turn, Rotate) and math.isclose(turn.heading, math.pi / 2)
    nx, ny = m.centre(step(CELL, "NE"))
    north = gen.send(Completed(Pose(ex, ey, math.pi / 2)))
    assert isinstance(north, Advance) and math.isclose(north.distance, m.cell_size)
    gen.send(Completed(Pose(nx, ny, math.pi / 2)))
    assert step(CELL, "NE") in m.covered
