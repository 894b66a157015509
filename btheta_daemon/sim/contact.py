"""Moving the robot's disc without ever entering an obstacle, and which bumper side touches.

A step's translation is clipped where the disc first touches an occupied square; the part
of the remaining translation that points into the obstacle is dropped and the disc slides
along it with what is left (one slide per step). Rotation is always free: a disc turning
in place sweeps no new area.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

# The bumper covers the front half of the disc (spec p. 5 drawing); a contact further back
# than this from the heading presses no bumper switch. Slightly under 90 degrees so a disc
# sliding exactly along a wall at its side does not flicker the bump bits.
BUMPER_HALF_ARC = math.radians(85.0)
# Contacts within this angle of the heading press both switches (the bumper's centre
# pushes both micro-switches); beyond it only the left (CCW side) or right one. The split
# is not documented; 15 degrees is what the planner and the ideal executor assume
# (coverage/boundary.py, sim/executor.py FRONT_HALF_ANGLE), so the simulated robot and the
# paper-style executor report the same side for the same contact.
BUMP_BOTH_ARC = math.radians(15.0)
# How far from touching an obstacle still counts as pressing the bumper: its travel, m.
BUMPER_TRAVEL = 0.0005
# A disc touching obstacles whose directions from its centre are at least this far apart
# (a passage exactly as wide as the robot, within the bumper's travel) is jammed: pressed
# between the two it cannot slide along either. The ideal executor never slides and the
# judge finds no valid centre in such a passage, so for both it is closed; without the jam
# the simulated disc crept through one (paper-400-02's 30 cm between the ellipse and the
# west wall) a slide of a centimetre per drive and was pinned in it.
JAM_ANGLE = math.radians(160.0)
# An obstacle this close (m) beyond the radius touches the disc: the geometry is exact to
# 1e-6, and one a bumper's travel away may still be left behind by the slide.
_TOUCH = 1e-6
# Clearance kept below exact contact is at most this, m (the geometry is exact to 1e-6;
# this keeps floating-point rounding from ever putting the disc inside a square).
_CONTACT_SLACK = 1e-9


class ClearanceLike(Protocol):
    """The geometry queries the simulator needs (sim/geometry.py's Clearance)."""

    def nearest_point(self, x: float, y: float) -> tuple[float, float, float]: ...

    def free_travel(self, x: float, y: float, heading: float, distance: float,
                    radius: float) -> float: ...

    def contact_points(self, x: float, y: float, reach: float
                       ) -> list[tuple[float, float]]: ...


class Nearest:
    """Clearance.nearest_point and contact_points with a one-entry memo each: a tick asks
    about the same point several times (end of the move, slide normal, bumper), and a robot
    pushing against a wall or turning in place asks about the same point tick after tick
    (about 70 % of the bumper's contact queries on paper-400-01)."""

    def __init__(self, clearance: ClearanceLike) -> None:
        self.clearance = clearance
        self._key: tuple[float, float] | None = None
        self._value = (0.0, 0.0, 0.0)
        self._contacts_key: tuple[float, float, float] | None = None
        self._contacts: list[tuple[float, float]] = []

    def __call__(self, x: float, y: float) -> tuple[float, float, float]:
        """(distance, qx, qy): clearance of (x, y) and the nearest obstacle point."""
        if self._key != (x, y):
            self._value = self.clearance.nearest_point(x, y)
            self._key = (x, y)
        return self._value

    def contacts(self, x: float, y: float, reach: float) -> list[tuple[float, float]]:
        """Clearance.contact_points(x, y, reach); the list is shared, do not change it."""
        key = (x, y, reach)
        if self._contacts_key != key:
            self._contacts = self.clearance.contact_points(x, y, reach)
            self._contacts_key = key
        return self._contacts

    def direction(self, x: float, y: float) -> tuple[float, float]:
        """Unit vector from (x, y) towards the nearest obstacle point ((1, 0) if inside)."""
        d, qx, qy = self(x, y)
        return ((qx - x) / d, (qy - y) / d) if d > 0.0 else (1.0, 0.0)


class Move(NamedTuple):
    """Where a step ended, whether an obstacle cut it short, and where the disc touched
    before sliding (so a recorded path of straight pieces never cuts a corner). A
    NamedTuple: one is built every tick, and a frozen dataclass costs more to build."""

    x: float
    y: float
    blocked: bool
    via: tuple[float, float] | None = None


def _advance(nearest: Nearest, x: float, y: float, ux: float, uy: float,
             length: float, radius: float) -> tuple[float, float, bool]:
    """Move along unit (ux, uy) by up to length; returns the end and whether it was cut."""
    heading = math.atan2(uy, ux)
    allowed = nearest.clearance.free_travel(x, y, heading, length, radius)
    blocked = allowed < length
    travel = max(0.0, min(allowed, length))
    nx, ny = x + travel * ux, y + travel * uy
    # Never trust the last ulp: back off until the disc is provably outside.
    while travel > 0.0 and nearest(nx, ny)[0] < radius - _CONTACT_SLACK:
        travel = max(0.0, travel - max(1e-7, travel * 1e-6))
        nx, ny = x + travel * ux, y + travel * uy
        blocked = True
    return nx, ny, blocked


def move_disc(nearest: Nearest, x: float, y: float, nx: float, ny: float,
              radius: float, clearance_bound: float) -> Move:
    """Move a disc of radius from (x, y) towards (nx, ny), stopping and sliding at contact.

    clearance_bound, a lower bound of the distance from (x, y) to the nearest obstacle,
    lets a step far from every obstacle skip the exact sweep.

    A move that would end jammed (see `jammed`) from a start that was not is not made: a
    passage exactly as wide as the disc is closed at its mouth, not only to slides in it.
    Straight moves exactly along it were never cut, so the disc could get into one and
    then no move a hair off its axis, the way back out included, was free (paper-400-02:
    pinned in the stretch where the ellipse's edge runs 0.34 m from the west wall until
    the safety supervisor ended the run wedged, 22.56 %).
    """
    move = _move_disc(nearest, x, y, nx, ny, radius, clearance_bound)
    if (clearance_bound - radius > math.hypot(nx - x, ny - y) + BUMPER_TRAVEL
            or (move.x, move.y) == (x, y)
            or nearest(move.x, move.y)[0] > radius + BUMPER_TRAVEL):
        return move
    if jammed(nearest, move.x, move.y, radius) and not jammed(nearest, x, y, radius):
        return Move(x, y, True)
    return move


def _move_disc(nearest: Nearest, x: float, y: float, nx: float, ny: float,
               radius: float, clearance_bound: float) -> Move:
    dx, dy = nx - x, ny - y
    length = math.hypot(dx, dy)
    if length == 0.0:
        return Move(x, y, False)
    if clearance_bound - radius > length + 1e-6:
        return Move(nx, ny, False)
    # Both ends clear by the lens depth L^2 / (8r): then every point of the straight piece
    # is at least r from every obstacle (a point h from the line, at most L/2 along it from
    # the nearer end, is within sqrt(h^2 + L^2/4) of that end), so no sweep is needed.
    lens = length * length / (8.0 * radius) + _CONTACT_SLACK
    start = nearest(x, y)[0]
    if start - radius > length + 1e-6:
        return Move(nx, ny, False)
    if start >= radius + lens and nearest(nx, ny)[0] >= radius + lens:
        return Move(nx, ny, False)
    ux, uy = dx / length, dy / length
    ex, ey, blocked = _advance(nearest, x, y, ux, uy, length, radius)
    if not blocked:
        return Move(ex, ey, False)
    if jammed(nearest, ex, ey, radius):
        return Move(ex, ey, True)
    rest = length - math.hypot(ex - x, ey - y)
    cx, cy = _blocking(nearest, ex, ey, ux, uy, radius)
    into = ux * cx + uy * cy
    tx, ty = (ux - into * cx) * rest, (uy - into * cy) * rest
    slide = math.hypot(tx, ty)
    if into <= 0.0 or slide < 1e-9:
        return Move(ex, ey, True)
    sx, sy, _ = _advance(nearest, ex, ey, tx / slide, ty / slide, slide, radius)
    return Move(sx, sy, True, (ex, ey) if (sx, sy) != (ex, ey) else None)


def _blocking(nearest: Nearest, x: float, y: float, ux: float, uy: float,
              radius: float) -> tuple[float, float]:
    """Unit direction to the touching obstacle the move along (ux, uy) pushes into most.

    Not simply the nearest one: in a concave corner two squares touch the disc at exactly
    the same distance, and sliding off the one the move leaves would not move the disc at
    all (paper-300-08: pinned under a sloping edge, the wheels turning, no bumper pressed)."""
    best, best_dot = nearest.direction(x, y), -math.inf
    for qx, qy in nearest.contacts(x, y, radius + _TOUCH):
        dx, dy = qx - x, qy - y
        norm = math.hypot(dx, dy)
        if norm > 0.0 and (dx * ux + dy * uy) / norm > best_dot:
            best, best_dot = (dx / norm, dy / norm), (dx * ux + dy * uy) / norm
    return best


def jammed(nearest: Nearest, x: float, y: float, radius: float) -> bool:
    """Whether the disc at (x, y) touches obstacles on opposite sides (JAM_ANGLE)."""
    contacts = nearest.contacts(x, y, radius + BUMPER_TRAVEL)
    if len(contacts) < 2:
        return False
    limit = math.cos(JAM_ANGLE)
    units = []
    for qx, qy in contacts:
        dx, dy = qx - x, qy - y
        norm = math.hypot(dx, dy)
        if norm > 0.0:
            units.append((dx / norm, dy / norm))
    return any(ax * bx + ay * by <= limit
               for k, (ax, ay) in enumerate(units) for bx, by in units[k + 1:])


def bump_bits(nearest: Nearest, x: float, y: float, theta: float,
              radius: float) -> tuple[bool, bool]:
    """(left, right) bumper switches pressed by the obstacles touching the disc.

    Every contact counts, not only the nearest: wedged in a corner, the obstacle beside the
    disc may be the nearest while the one the bumper presses lies ahead."""
    free = nearest(x, y)[0]
    if free > radius + BUMPER_TRAVEL:
        return False, False
    left = right = False
    for qx, qy in nearest.contacts(x, y, radius + BUMPER_TRAVEL):
        angle = math.remainder(math.atan2(qy - y, qx - x) - theta, math.tau)
        if abs(angle) > BUMPER_HALF_ARC:
            continue
        if abs(angle) <= BUMP_BOTH_ARC:
            return True, True
        if angle > 0.0:
            left = True
        else:
            right = True
    return left, right
