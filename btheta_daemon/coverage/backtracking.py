"""The backtracking mechanism of section 3.3: backtracking points (eqs. 5-8), the list L,
and how the robot leaves the next starting point (eqs. 12-14).

"Blocked" is a blocked position of Algorithm 2 as memory knows it: a covered cell of M or a
cell the robot bumped into; every other cell is "uncovered".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

from btheta_daemon.coverage.model_m import (
    DIRECTION_NAMES,
    DIRECTIONS,
    Cell,
    ModelM,
    direction_heading,
    step,
)
from btheta_daemon.pose import wrap_angle

# The eight b(s_i, s_j) terms of eq. 6 with s1..s8 = E, NE, N, NW, W, SW, S, SE: the
# uncovered side cell s_i and the blocked corner cell s_j of each sub-figure of Fig. 5.
SIGMA_TERMS: tuple[tuple[str, str], ...] = (
    ("E", "NE"), ("E", "SE"), ("W", "NW"), ("W", "SW"),
    ("N", "NE"), ("N", "NW"), ("S", "SW"), ("S", "SE"),
)

# The neighbour offsets in the order of DIRECTION_NAMES, and SIGMA_TERMS as indices into it.
_OFFSETS: tuple[Cell, ...] = tuple(DIRECTIONS[name] for name in DIRECTION_NAMES)
_SIGMA_INDICES: tuple[tuple[int, int], ...] = tuple(
    (DIRECTION_NAMES.index(side), DIRECTION_NAMES.index(corner))
    for side, corner in SIGMA_TERMS)

# Section 3.3.2, after eq. 13: at the starting point the robot leaves N or S; when N is
# blocked it takes the first free of NE, E, SE, NW, W, SW, when S is blocked the first free
# of SE, E, NE, SW, W, NW.
START_ORDER_NORTH: tuple[str, ...] = ("N", "NE", "E", "SE", "NW", "W", "SW", "S")
START_ORDER_SOUTH: tuple[str, ...] = ("S", "SE", "E", "NE", "SW", "W", "NW", "N")


def b_term(uncovered: Callable[[Cell], bool], cell: Cell, side: str, corner: str) -> int:
    """b(s_i, s_j) of eq. 5: 1 when s_i is uncovered and s_j is blocked."""
    return int(uncovered(step(cell, side)) and not uncovered(step(cell, corner)))


def sigma(model: ModelM, cell: Cell) -> int:
    """Sigma(s) of eq. 6, on what memory knows."""
    def uncovered(c: Cell) -> bool:
        return not model.is_blocked(c)
    return sum(b_term(uncovered, cell, side, corner) for side, corner in SIGMA_TERMS)


def is_backtracking_point(model: ModelM, cell: Cell) -> bool:
    """Eq. 7: a covered cell is a backtracking point when Sigma(s) >= 1."""
    return cell in model.covered and sigma(model, cell) >= 1


def backtracking_list(model: ModelM, cells: Iterable[Cell] | None = None) -> list[Cell]:
    """L of eq. 8 over the given covered cells (all of M when None), in M's order.

    A cell whose eight neighbours are all blocked is remembered as settled and skipped
    from then on: blocked positions stay blocked (covered cells stay covered, obstacles
    stay known), so its Sigma stays 0."""
    source = model.order if cells is None else cells
    if not model.has_prior:
        return _plain_backtracking_list(model, source)
    out = []
    for cell in source:
        if cell in model.settled or cell not in model.covered:
            continue
        blocked = {name: model.is_blocked(step(cell, name)) for name in DIRECTION_NAMES}
        if all(blocked.values()):
            model.settled.add(cell)
        elif any(not blocked[side] and blocked[corner] for side, corner in SIGMA_TERMS):
            out.append(cell)
    return out


def _plain_backtracking_list(model: ModelM, source: Iterable[Cell]) -> list[Cell]:
    """backtracking_list on a grid without a prior: blocked is then only membership of
    the blocked or covered sets, asked here directly (the same answers, no side effects)."""
    out = []
    settled, covered, obstacles = model.settled, model.covered, model.blocked
    for cell in source:
        if cell in settled or cell not in covered:
            continue
        x, y = cell
        blocked = [(x + dx, y + dy) in obstacles or (x + dx, y + dy) in covered
                   for dx, dy in _OFFSETS]
        if all(blocked):
            settled.add(cell)
        elif any(not blocked[side] and blocked[corner] for side, corner in _SIGMA_INDICES):
            out.append(cell)
    return out


def start_directions(model: ModelM, cell: Cell, prefer_north: bool = True) -> list[str]:
    """The directions in which to leave the starting point, first choice first (eq. 14).

    Blocked neighbours are left out; the robot still has to try the rest with its bumpers.
    """
    order = START_ORDER_NORTH if prefer_north else START_ORDER_SOUTH
    return [name for name in order if not model.is_blocked(step(cell, name))]


def segment_heading(a: tuple[float, float], b: tuple[float, float]) -> float:
    """beta_i of eq. 12: the heading from point a to point b, in (-pi, pi]."""
    return wrap_angle(math.atan2(b[1] - a[1], b[0] - a[0]))


def turn_angle(target: float, heading: float) -> float:
    """alpha of eqs. 13 and 14: the turn from heading to target, in (-pi, pi]."""
    return wrap_angle(target - heading)


def start_turn(model: ModelM, cell: Cell, heading: float,
               prefer_north: bool = True) -> tuple[str, float] | None:
    """Eq. 14: the first free start direction and the turn alpha_n = gamma - theta_n."""
    names = start_directions(model, cell, prefer_north)
    if not names:
        return None
    return names[0], turn_angle(direction_heading(names[0]), heading)
