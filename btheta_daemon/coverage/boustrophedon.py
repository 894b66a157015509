"""The boustrophedon motion (section 3.2.2, Algorithm 2), cell by cell on model M.

At each cell the robot keeps its vertical direction (N or S) while that cell is free, else
takes the other vertical direction, else a lateral one: the side whose three cells memory
shows blocked is where it came from, so it tries the other side first (NE, E, SE when moving
N with the west blocked; SE, E, NE when moving S; mirrored for the west). A move that bumps
marks its cell blocked; if the obstacle's boundary is not in B yet the boundary mode covers
it first (B-Theta* only), then the robot goes back to its cell and carries on. A cell with
all eight neighbours blocked is an ending point.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from btheta_daemon.coverage.actions import Bumped, MotionKind
from btheta_daemon.coverage.boundary import BoundaryFollower, choose_mode
from btheta_daemon.coverage.boundary_run import BoundaryMemory, follow_boundary, go_back
from btheta_daemon.coverage.gaps import SideCache, open_floor, square_floor
from btheta_daemon.coverage.model_m import Cell, ModelM, step
from btheta_daemon.coverage.robot import Behaviour, Robot
from btheta_daemon.coverage.swept_route import way_back

VERTICAL_OPPOSITE = {"N": "S", "S": "N"}
# Lateral directions per vertical direction and side (section 3.2.2).
LATERAL: dict[tuple[str, str], tuple[str, ...]] = {
    ("N", "E"): ("NE", "E", "SE"), ("N", "W"): ("NW", "W", "SW"),
    ("S", "E"): ("SE", "E", "NE"), ("S", "W"): ("SW", "W", "NW"),
}
# A contact counts as on a boundary already in B when a square of B is centred within this
# many radii of it. The paper's test (inside a square of side d) also claims contacts with a
# second obstacle across a passage the robot fits through; squares lie every r along the
# path, so a contact on the followed curve is within r / 2 of one (plus the sawtooth).
KNOWN_BOUNDARY_RADII = 0.75
SIDE_CELLS = {"E": ("NE", "E", "SE"), "W": ("NW", "W", "SW")}
# Where (in radii across and ahead of a lane's end) unswept floor makes the robot drive on to
# contact: between this lane and the next, just beyond the end, where two discs ending at
# cell centres leave a scallop unless the boundary sweep reached it.
PROBE_SAMPLE_ACROSS = (-0.9, 0.9)
PROBE_SAMPLE_AHEAD = (0.5, 0.8)


def direction_order(model: ModelM, cell: Cell, vertical: str, side: str) -> list[str]:
    """The directions to try from cell, best first, leaving out those memory blocks."""
    def blocked(name: str) -> bool:
        return model.is_blocked(step(cell, name))

    west_done = all(blocked(n) for n in SIDE_CELLS["W"])
    east_done = all(blocked(n) for n in SIDE_CELLS["E"])
    if west_done and not east_done:
        first = "E"
    elif east_done and not west_done:
        first = "W"
    else:
        first = side
    other = "W" if first == "E" else "E"
    order = [vertical, VERTICAL_OPPOSITE[vertical],
             *LATERAL[(vertical, first)], *LATERAL[(vertical, other)]]
    return [name for name in order if not blocked(name) and not _cut_corner(model, cell, name)]


def _cut_corner(model: ModelM, cell: Cell, name: str) -> bool:
    """A diagonal move past a cell known to hold an obstacle is not tried: the disc would
    sweep that cell's corner. Besides saving a bump, this keeps the cell diagonally across
    unprobed, so the lane that reaches it later still drives to contact at its end."""
    if len(name) != 2:
        return False
    return (model.has_obstacle(step(cell, name[0])) or model.has_obstacle(step(cell, name[1])))


def next_heading_state(name: str, vertical: str, side: str) -> tuple[str, str]:
    """(vertical, side) after a move in direction name: lateral moves turn the robot round."""
    if name in VERTICAL_OPPOSITE:
        return name, side
    new_side = "E" if "E" in name else "W"
    return VERTICAL_OPPOSITE[vertical], new_side


class Mover:
    """Moves between cells of M with the bump handling every mode shares."""

    def __init__(self, robot: Robot, boundary: bool,
                 on_boundary_done: Callable[[], None] | None = None) -> None:
        self.robot = robot
        self.boundary = boundary
        self.on_boundary_done = on_boundary_done
        self.memory = BoundaryMemory(robot.params.radius)
        self._follows = 0
        # Each closed loop's polygon filled once (gaps.py); the gap sweep reads it too.
        self.sides: SideCache = {}

    def move(self, cell: Cell, target: Cell, kind: MotionKind) -> Behaviour[bool]:
        """Drive from cell's centre to target's; True when the robot got there."""
        robot = self.robot
        here = robot.m.centre(cell)
        obs = yield from robot.drive_to(robot.m.centre(target), kind)
        if not isinstance(obs, Bumped):
            robot.m.add(target)
            return True
        robot.m.mark_blocked(target, touched=True)
        if self.boundary and not robot.b.near(obs.pose.x, obs.pose.y,
                                              KNOWN_BOUNDARY_RADII * robot.params.radius):
            yield from self._boundary_loop(cell, obs)
        yield from self.return_to(here, (obs.pose.x, obs.pose.y), kind)
        return False

    def _boundary_loop(self, cell: Cell, bump: Bumped) -> Behaviour[None]:
        robot = self.robot
        mode = choose_mode(robot.m, cell, bump.pose.theta, robot.rng)
        follower = BoundaryFollower(robot, mode, bump)
        self._follows += 1
        closed = yield from follow_boundary(robot, follower, self.memory, self._follows)
        robot.boundary_paths.append(list(follower.path))
        if closed:
            robot.stats.boundary_loops += 1
        elif closed is None:
            robot.stats.boundary_stops += 1
        else:
            # Lost or stuck: the way back is the way it came, which the disc swept free.
            robot.stats.boundary_aborts += 1
            back = way_back(robot.swept, robot.params.radius, robot.xy, follower.path[::-1])
            yield from go_back(robot, follower, back)
        if self.on_boundary_done is not None:
            self.on_boundary_done()

    def return_to(self, point: tuple[float, float], via: tuple[float, float],
                  kind: MotionKind) -> Behaviour[bool]:
        """Drive back to point; if the direct line bumps, go by via (a point known to have a
        free straight line to point) first."""
        robot = self.robot
        for _ in range(3):
            obs = yield from robot.drive_to(point, kind)
            if not isinstance(obs, Bumped):
                return True
            if math.dist(robot.xy, via) > 1e-9:
                yield from robot.drive_to(via, kind)
        return math.dist(robot.xy, point) <= 1e-6


def boustrophedon(robot: Robot, mover: Mover, cell: Cell, vertical: str = "N",
                  side: str = "E") -> Behaviour[Cell]:
    """One boustrophedon motion from cell; returns its ending point.

    Each failed try marks its cell blocked (and may have run a boundary loop that taught
    more), so the order is ranked again after every try; the loop ends because every try
    either covers a cell or blocks one (a dogleg is tried once per cell and direction).
    """
    tried: set[tuple[Cell, str]] = set()
    while True:
        order = direction_order(robot.m, cell, vertical, side)
        lane_ends = not order or order[0] != vertical
        if lane_ends and _needs_probe(robot, cell, vertical, mover.sides):
            yield from _probe(robot, cell, vertical, mover.sides)
        if not order:
            dogleg = _dogleg(robot.m, cell, vertical, side, tried)
            if dogleg is None:
                return cell
            name, via = dogleg
            tried.add((cell, name))
            if (yield from _move_via(robot, mover, cell, via, step(cell, name))):
                vertical, side = next_heading_state(name, vertical, side)
                cell = step(cell, name)
            continue
        name = order[0]
        target = step(cell, name)
        if (yield from mover.move(cell, target, "boustrophedon")):
            vertical, side = next_heading_state(name, vertical, side)
            cell = target


def _dogleg(model: ModelM, cell: Cell, vertical: str, side: str,
            tried: set[tuple[Cell, str]]) -> tuple[str, Cell] | None:
    """At what would be an ending point, an open diagonal neighbour left out only because a
    diagonal move would graze a known obstacle, reached instead through the covered cell
    beside it (two orthogonal steps): the name of the diagonal and the cell to pass."""
    order = [vertical, VERTICAL_OPPOSITE[vertical], *LATERAL[(vertical, side)],
             *LATERAL[(vertical, "W" if side == "E" else "E")]]
    for name in order:
        if len(name) != 2 or model.is_blocked(step(cell, name)) or (cell, name) in tried:
            continue
        for via_name in (name[0], name[1]):
            via = step(cell, via_name)
            if via in model.covered:
                return name, via
    return None


def _move_via(robot: Robot, mover: Mover, cell: Cell, via: Cell, target: Cell
              ) -> Behaviour[bool]:
    """Drive to the covered cell via, then on to target; back to cell when that fails."""
    here = robot.m.centre(cell)
    obs = yield from robot.drive_to(robot.m.centre(via), "boustrophedon")
    if isinstance(obs, Bumped):
        yield from robot.drive_to(here, "boustrophedon")
        return False
    if (yield from mover.move(via, target, "boustrophedon")):
        return True
    yield from robot.drive_to(here, "boustrophedon")
    return False


def _needs_probe(robot: Robot, cell: Cell, vertical: str, sides: SideCache) -> bool:
    """Whether the lane ends at a cell memory blocked without contact (an obstacle inferred
    from a loop, or floor the boundary sweep covered) with floor left unswept between this
    lane and the next ones beyond the lane's end."""
    m = robot.m
    ahead = step(cell, vertical)
    if not m.is_blocked(ahead) or ahead in m.touched:
        return False
    x, y = m.centre(cell)
    r = robot.params.radius
    sign = 1.0 if vertical == "N" else -1.0

    def left(px: float, py: float) -> bool:
        if robot.params.short_probes:
            # Unswept floor on a loop's obstacle side is obstacle: no scallop to sweep there.
            return open_floor(robot.swept, robot.loops, px, py, sides)
        return not robot.swept.is_swept(px, py)

    return any(left(x + dx * r, y + sign * dy * r)
               for dx in PROBE_SAMPLE_ACROSS for dy in PROBE_SAMPLE_AHEAD)


def reach_into(robot: Robot, cell: Cell, target: Cell, sides: SideCache) -> float | None:
    """How far to drive on from cell's centre towards target's (the cell past a lane's
    end) for the disc to sweep the floor left in both squares, when target's holds a known
    obstacle (a closed loop's obstacle side) and everything else there is swept; 0 when
    nothing is left. None when that needs about the whole cell or nothing is known there:
    then the drive goes on to contact."""
    m = robot.m
    half = 0.5 * m.cell_size
    tx, ty = m.centre(target)
    ahead_floor = square_floor(robot.swept, robot.loops, tx, ty, half, sides)
    if ahead_floor is None or not ahead_floor.obstacle:
        return None
    x, y = m.centre(cell)
    here_floor = square_floor(robot.swept, robot.loops, x, y, half, sides)
    points = ahead_floor.open_points if here_floor is None else np.vstack(
        (ahead_floor.open_points, here_floor.open_points))
    if len(points) == 0:
        return 0.0
    r = robot.params.radius
    dx = np.minimum(np.abs(points[:, 0] - x), r)
    ahead = (points[:, 1] - y) * (1.0 if ty > y else -1.0)
    # The centre must come within r of every point (those behind it are already swept).
    need = float(np.max(ahead - np.sqrt(r * r - dx * dx)))
    if need <= 0.0:
        return 0.0
    # One raster cell more against the raster's sampling.
    need += robot.swept.cell
    return need if need < m.cell_size - robot.swept.cell else None


def _probe(robot: Robot, cell: Cell, vertical: str, sides: SideCache) -> Behaviour[None]:
    """Drive on along the lane until contact (at most a cell, or as far as what is left
    of the square ahead needs: reach_into) and back to the cell centre: the disc sweeps
    the scallops a lane ending at a cell centre leaves before the wall."""
    m = robot.m
    ahead = step(cell, vertical)
    m.touched.add(ahead)
    reach = reach_into(robot, cell, ahead, sides) if robot.params.short_probes else None
    if reach == 0.0:
        return
    heading = math.pi / 2 if vertical == "N" else -math.pi / 2
    obs = yield from robot.drive(heading, m.cell_size if reach is None else reach,
                                 "boustrophedon")
    if reach is None and not isinstance(obs, Bumped):
        # The cell ahead is free (swept by the boundary mode, or the loop's claim was off).
        m.add(ahead)
    yield from robot.drive_to(m.centre(cell), "boustrophedon")
