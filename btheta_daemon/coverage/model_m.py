"""Model M (eq. 4): the partial grid of covered cells, plus the cells known to be blocked.

Cells are squares of side d (the robot's diameter) centred on the grid anchored at the start
position, which is the centre of cell (0, 0). Cell (i, j) has its centre at (i d, j d) in the
planner frame. A cell is covered when the robot has occupied its centre; it is known blocked
when the robot bumped while driving to it (section 3.2.2: a blocked position is an obstacle,
found by the sensors, or a covered cell, found in memory).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Container, Iterator

Cell = tuple[int, int]

# The eight directions as grid offsets, in the order of N(s) in eq. 6: E, NE, N, NW, W, SW,
# S, SE. The heading of direction k is gamma = k pi / 4 (eq. 14).
DIRECTIONS: dict[str, Cell] = {
    "E": (1, 0), "NE": (1, 1), "N": (0, 1), "NW": (-1, 1),
    "W": (-1, 0), "SW": (-1, -1), "S": (0, -1), "SE": (1, -1),
}
DIRECTION_NAMES: tuple[str, ...] = tuple(DIRECTIONS)


def direction_heading(name: str) -> float:
    """gamma of eq. 14: the heading (radians, in (-pi, pi]) of a grid direction."""
    di, dj = DIRECTIONS[name]
    return math.atan2(dj, di)


def step(cell: Cell, name: str) -> Cell:
    """The neighbour of cell in the named direction."""
    di, dj = DIRECTIONS[name]
    return (cell[0] + di, cell[1] + dj)


class ModelM:
    """The covered cells (eq. 4) and the cells the robot found blocked, on one grid."""

    def __init__(self, cell_size: float, origin: tuple[float, float] = (0.0, 0.0),
                 prior: Callable[[tuple[float, float], float], bool] | None = None) -> None:
        """origin: planner-frame centre of cell (0, 0). prior(centre, half): whether a cell
        was swept whole before this grid existed (a grid laid later, over known floor)."""
        if not cell_size > 0.0:
            raise ValueError(f"cell size {cell_size} must be > 0")
        self.cell_size = cell_size
        self.origin = origin
        self._prior = prior
        self._prior_memo: dict[Cell, bool] = {}
        self.covered: set[Cell] = set()
        self.blocked: set[Cell] = set()
        # Blocked cells the robot drove into up to contact (the others were inferred, e.g.
        # from the obstacle side of a closed boundary loop).
        self.touched: set[Cell] = set()
        # Order of first coverage; the planner's figures and stats read it.
        self.order: list[Cell] = []
        # Covered cells found with all eight neighbours blocked (backtracking.py): they
        # can never again be backtracking points or have an unexplained neighbour.
        self.settled: set[Cell] = set()

    def centre(self, cell: Cell) -> tuple[float, float]:
        """The planner-frame position of the cell's centre."""
        return (self.origin[0] + cell[0] * self.cell_size,
                self.origin[1] + cell[1] * self.cell_size)

    def cell_at(self, x: float, y: float) -> Cell:
        """The cell whose square contains the planner-frame point (x, y)."""
        return (math.floor((x - self.origin[0]) / self.cell_size + 0.5),
                math.floor((y - self.origin[1]) / self.cell_size + 0.5))

    def add(self, cell: Cell) -> bool:
        """M = M u {s} (eq. 4); True when the cell was new. A covered cell is not blocked."""
        self.blocked.discard(cell)
        if cell in self.covered:
            return False
        self.covered.add(cell)
        self.order.append(cell)
        return True

    def mark_blocked(self, cell: Cell, touched: bool = False) -> None:
        """Remember that the robot could not reach this cell (an obstacle is there);
        touched: it found so by driving towards it until contact."""
        if cell not in self.covered:
            self.blocked.add(cell)
            if touched:
                self.touched.add(cell)

    def _swept_before(self, cell: Cell) -> bool:
        if self._prior is None:
            return False
        known = self._prior_memo.get(cell)
        if known is None:
            known = self._prior(self.centre(cell), 0.5 * self.cell_size)
            self._prior_memo[cell] = known
        return known

    def is_covered(self, cell: Cell) -> bool:
        if cell in self.covered:
            return True
        return self._prior is not None and self._swept_before(cell)

    def is_blocked(self, cell: Cell) -> bool:
        """A blocked position of Algorithm 2 as far as memory tells: covered or obstacle."""
        # is_covered inlined: the boustrophedon asks this of every neighbour at every step.
        if cell in self.blocked or cell in self.covered:
            return True
        return self._prior is not None and self._swept_before(cell)

    @property
    def has_prior(self) -> bool:
        """Whether cells may count as covered by a sweep before the grid existed (then
        asking about a cell fixes its answer: see _swept_before)."""
        return self._prior is not None

    def has_obstacle(self, cell: Cell) -> bool:
        """True when the robot found this cell blocked by an obstacle (not merely covered)."""
        return cell in self.blocked

    def neighbours(self, cell: Cell) -> Iterator[tuple[str, Cell]]:
        """The eight neighbours s1..s8 of eq. 6 (E, NE, N, NW, W, SW, S, SE) with names."""
        for name in DIRECTION_NAMES:
            yield name, step(cell, name)

    @property
    def passable(self) -> Container[Cell]:
        """M as the passable set of the backtracking search (eq. 11): the covered set
        itself when no cell was swept before the grid (a set's membership test is the
        search's inner loop), else the model."""
        return self.covered if self._prior is None else self

    def __contains__(self, cell: object) -> bool:
        """M as the passable set of the backtracking search (eq. 11): a cell only swept
        before the grid stops counting once the robot found its centre out of reach."""
        if cell in self.covered:
            return True
        return isinstance(cell, tuple) and cell not in self.blocked and self._swept_before(cell)

    def __len__(self) -> int:
        return len(self.covered)
