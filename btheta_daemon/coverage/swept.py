"""The floor the robot's disc has swept, as the robot itself knows it (odometry only).

A raster over the planner frame, grown on demand, where a cell is swept when its centre lay
inside the disc at some point of a motion. Beyond the paper: the gap sweep (coverage/gaps.py)
reads it to find the places no motion reached.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

BoolGrid = npt.NDArray[np.bool_]

# Raster cells per robot diameter: fine enough that a gap the size of a cell corner between
# four discs (about d / 5 across) shows as several cells.
CELLS_PER_DIAMETER = 10
# Initial raster half-size in diameters around the start; it grows by doubling.
INITIAL_HALF_DIAMETERS = 16
# A cell centre this much (metres) inside the disc's rim counts as swept: never claim more
# than the disc covered because of rounding.
RIM_MARGIN = 1e-9
# Sweeps deferred at most before they are marked (they are marked in batches, which costs
# a few microseconds a sweep instead of some fifty one by one).
PENDING_SWEEPS = 512
# Box sides (raster cells) up to which deferred sweeps are marked together, padded to the
# side; a sweep is some 11 cells across (the disc) plus its length. Larger boxes (lanes)
# are marked one by one.
BATCH_SIDES = (13, 24, 48)

# A deferred sweep: its box's first row and column, rows and columns, the segment's ends.
_Pending = tuple[int, int, int, int, float, float, float, float]
# The box of no pending sweep (first row and column above the last).
_NO_BOX = (1 << 62, 1 << 62, -(1 << 62), -(1 << 62))


class SweptMap:
    """A growable boolean raster of swept floor, cell size diameter / CELLS_PER_DIAMETER."""

    def __init__(self, diameter: float) -> None:
        self.radius = diameter / 2.0
        self.cell = diameter / CELLS_PER_DIAMETER
        n = 2 * INITIAL_HALF_DIAMETERS * CELLS_PER_DIAMETER
        self._grid: BoolGrid = np.zeros((n, n), dtype=bool)
        # Sweeps not yet marked: (first row, first column, rows, columns) of the box and
        # the segment's ends.
        self._pending: list[_Pending] = []
        # The rows and columns (first, first, last, last) all pending boxes lie in.
        self._pending_box = _NO_BOX
        # Planner-frame position of the lower-left corner of raster cell [0, 0].
        self.x0 = -n / 2 * self.cell
        self.y0 = -n / 2 * self.cell
        self._centres_key: tuple[float, float, tuple[int, ...]] | None = None
        self._xs: npt.NDArray[np.float64] = np.zeros(0)
        self._ys: npt.NDArray[np.float64] = np.zeros(0)

    def index(self, x: float, y: float) -> tuple[int, int]:
        """(row, column) of the raster cell holding the planner-frame point."""
        return (math.floor((y - self.y0) / self.cell), math.floor((x - self.x0) / self.cell))

    def indices(self, xs: npt.ArrayLike, ys: npt.ArrayLike
                ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """`index` for many points at once: (rows, columns) arrays."""
        rows = np.floor((np.asarray(ys, dtype=float) - self.y0) / self.cell)
        cols = np.floor((np.asarray(xs, dtype=float) - self.x0) / self.cell)
        return rows.astype(np.int64), cols.astype(np.int64)

    def centre(self, row: int, col: int) -> tuple[float, float]:
        return (self.x0 + (col + 0.5) * self.cell, self.y0 + (row + 0.5) * self.cell)

    def centres(self, rows: npt.NDArray[np.int64], cols: npt.NDArray[np.int64]
                ) -> npt.NDArray[np.float64]:
        """`centre` for many cells at once: one (x, y) row per cell."""
        return np.column_stack((self.x0 + (cols + 0.5) * self.cell,
                                self.y0 + (rows + 0.5) * self.cell))

    def corner_near(self, x: float, y: float) -> tuple[float, float]:
        """The raster cell corner nearest the point. A grid of cells one diameter wide
        centred there has its cell edges on raster cell edges; centred anywhere else, two
        touching lanes of that grid may share their rim along a line of raster centres,
        which neither claims (a centre must lie inside the disc), and a whole grid's lanes
        then leave a strip of unswept raster between each pair."""
        col = round((x - self.x0) / self.cell)
        row = round((y - self.y0) / self.cell)
        return (self.x0 + col * self.cell, self.y0 + row * self.cell)

    def _ensure(self, xmin: float, ymin: float, xmax: float, ymax: float) -> None:
        """Grow the raster (doubling) until it holds the box."""
        while True:
            rows, cols = self._grid.shape
            r0, c0 = self.index(xmin, ymin)
            r1, c1 = self.index(xmax, ymax)
            if r0 >= 0 and c0 >= 0 and r1 < rows and c1 < cols:
                return
            grown = np.zeros((rows * 2, cols * 2), dtype=bool)
            grown[rows // 2:rows // 2 + rows, cols // 2:cols // 2 + cols] = self._grid
            self._grid = grown
            self.x0 -= cols // 2 * self.cell
            self.y0 -= rows // 2 * self.cell

    @property
    def grid(self) -> BoolGrid:
        """The raster (row y, column x); True where swept. Sweeps not yet marked are
        marked first."""
        self._mark_pending()
        return self._grid

    @grid.setter
    def grid(self, value: BoolGrid) -> None:
        self._mark_pending()
        self._grid = value

    def sweep(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """Mark the capsule swept by the disc moving straight from (x0, y0) to (x1, y1).

        The marking is deferred until the raster is next read (or grows, or PENDING_SWEEPS
        wait): sweeps of one box shape are then marked together, each exactly as alone."""
        r = self.radius
        xmin, ymin = min(x0, x1) - r, min(y0, y1) - r
        xmax, ymax = max(x0, x1) + r, max(y0, y1) + r
        row0, col0 = self.index(xmin, ymin)
        row1, col1 = self.index(xmax, ymax)
        rows, cols = self._grid.shape
        if row0 < 0 or col0 < 0 or row1 >= rows or col1 >= cols:
            # Pending sweeps are marked on the raster (cell centres) they were made on.
            self._mark_pending()
            self._ensure(xmin, ymin, xmax, ymax)
            row0, col0 = self.index(xmin, ymin)
            row1, col1 = self.index(xmax, ymax)
        self._pending.append((row0, col0, row1 - row0 + 1, col1 - col0 + 1, x0, y0, x1, y1))
        b = self._pending_box
        self._pending_box = (min(b[0], row0), min(b[1], col0), max(b[2], row1), max(b[3], col1))
        if len(self._pending) >= PENDING_SWEEPS:
            self._mark_pending()

    def _mark_pending(self) -> None:
        """Mark the deferred sweeps: those with small boxes together (padded to one box
        size per batch), the others one by one."""
        pending = self._pending
        if not pending:
            return
        self._pending = []
        self._pending_box = _NO_BOX
        batches: dict[int, list[_Pending]] = {}
        for item in pending:
            side = next((b for b in BATCH_SIDES if item[2] <= b and item[3] <= b), 0)
            if side:
                batches.setdefault(side, []).append(item)
            else:
                self._mark_one(item)
        for items in batches.values():
            if len(items) == 1:
                self._mark_one(items[0])
            else:
                self._mark_batch(items)

    def _mark_one(self, item: _Pending) -> None:
        row0, col0, h, w, x0, y0, x1, y1 = item
        xs, ys = self._centres()
        # Offsets from the segment's start, broadcast row (y) against column (x).
        px = xs[col0:col0 + w] - x0
        py = ys[row0:row0 + h] - y0
        ax, ay = x1 - x0, y1 - y0
        length2 = ax * ax + ay * ay
        # A segment of length 0 is a disc: u = 0.
        scale = 1.0 / length2 if length2 > 0.0 else 0.0
        limit = self.radius - RIM_MARGIN
        if ax == 0.0 or ay == 0.0:
            inside = _axis_capsule(px, py, ax, ay, scale, limit)
        else:
            inside = _capsule(px, py, ax, ay, scale, limit)
        window = self._grid[row0:row0 + h, col0:col0 + w]
        np.logical_or(window, inside, out=window)

    def _mark_batch(self, items: list[_Pending]) -> None:
        """Mark sweeps together over boxes padded to the largest of theirs (the padding
        left out): each cell is tested exactly as `_mark_one` tests it."""
        xs, ys = self._centres()
        table = np.asarray(items, dtype=float)
        first = table[:, :2].astype(np.int64)
        sizes = table[:, 2:4].astype(np.int64)
        h, w = int(sizes[:, 0].max()), int(sizes[:, 1].max())
        rows_at = first[:, :1] + np.arange(h)
        cols_at = first[:, 1:] + np.arange(w)
        inside = _capsules(xs[np.minimum(cols_at, xs.size - 1)],
                           ys[np.minimum(rows_at, ys.size - 1)], table[:, 4:],
                           self.radius - RIM_MARGIN)
        inside &= (np.arange(h) < sizes[:, :1])[:, :, None]
        inside &= (np.arange(w) < sizes[:, 1:])[:, None, :]
        shape = inside.shape
        self._grid[np.broadcast_to(rows_at[:, :, None], shape)[inside],
                   np.broadcast_to(cols_at[:, None, :], shape)[inside]] = True

    def _centres(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The planner-frame x of every raster column's centre and y of every row's, as
        `centre` gives them (kept until the raster grows)."""
        key = (self.x0, self.y0, self._grid.shape)
        if self._centres_key != key:
            rows, cols = self._grid.shape
            self._xs = np.asarray(self.x0 + (np.arange(cols) + 0.5) * self.cell,
                                  dtype=np.float64)
            self._ys = np.asarray(self.y0 + (np.arange(rows) + 0.5) * self.cell,
                                  dtype=np.float64)
            self._centres_key = key
        return self._xs, self._ys

    def _pending_within(self, r0: int, c0: int, r1: int, c1: int) -> bool:
        """Whether a deferred sweep's box meets rows r0..r1, columns c0..c1 (no other
        deferred sweep can mark a cell there)."""
        b = self._pending_box
        if b[0] > r1 or r0 > b[2] or b[1] > c1 or c0 > b[3]:
            return False
        return any(row0 <= r1 and r0 < row0 + h and col0 <= c1 and c0 < col0 + w
                   for row0, col0, h, w, *_ in self._pending)

    def is_swept(self, x: float, y: float) -> bool:
        row, col = self.index(x, y)
        rows, cols = self._grid.shape
        if not (0 <= row < rows and 0 <= col < cols):
            return False
        # Sweeps only ever mark cells: a cell marked already needs no pending sweep.
        if self._grid[row, col]:
            return True
        if not self._pending_within(row, col, row, col):
            return False
        self._mark_pending()
        return bool(self._grid[row, col])

    def square_box(self, cx: float, cy: float, half: float
                   ) -> tuple[int, int, int, int] | None:
        """The first row and column and the last row and column of the raster cells centred
        inside the square; None when the square is not wholly inside the raster."""
        r0, c0 = self.index(cx - half + 0.5 * self.cell, cy - half + 0.5 * self.cell)
        r1, c1 = self.index(cx + half - 0.5 * self.cell, cy + half - 0.5 * self.cell)
        rows, cols = self._grid.shape
        if r0 < 0 or c0 < 0 or r1 >= rows or c1 >= cols:
            return None
        return r0, c0, r1, c1

    def square_swept(self, cx: float, cy: float, half: float) -> bool:
        """True when every raster cell centred inside the square is swept."""
        box = self.square_box(cx, cy, half)
        if box is None:
            return False
        r0, c0, r1, c1 = box
        if self._grid[r0:r1 + 1, c0:c1 + 1].all():
            return True
        if not self._pending_within(r0, c0, r1, c1):
            return False
        self._mark_pending()
        return bool(self._grid[r0:r1 + 1, c0:c1 + 1].all())

    def disc_swept(self, cx: float, cy: float, radius: float) -> bool:
        """True when every raster cell centred within radius plus one raster cell of the
        point is swept: then the disc of that radius there lies inside floor the robot's
        disc swept. The raster only samples cell centres: with less than a whole cell to
        spare, the row of centres just beyond the disc's rim may lie inside the wall the
        robot touched, out of the test's reach, and a disc 1 cm into the wall would pass."""
        reach = radius + self.cell
        r0, c0 = self.index(cx - reach, cy - reach)
        r1, c1 = self.index(cx + reach, cy + reach)
        rows, cols = self._grid.shape
        if r0 < 0 or c0 < 0 or r1 >= rows or c1 >= cols:
            return False
        centres_x, centres_y = self._centres()
        ys = centres_y[r0:r1 + 1] - cy
        xs = centres_x[c0:c1 + 1] - cx
        near = ys[:, None] ** 2 + xs[None, :] ** 2 <= reach * reach
        if self._grid[r0:r1 + 1, c0:c1 + 1][near].all():
            return True
        if not self._pending_within(r0, c0, r1, c1):
            return False
        self._mark_pending()
        return bool(self._grid[r0:r1 + 1, c0:c1 + 1][near].all())

    def fill_polygon(self, points: list[tuple[float, float]]) -> BoolGrid:
        """The raster cells whose centres lie inside the closed polygon (even-odd rule)."""
        mask = np.zeros_like(self._grid)
        r0, c0, inside = self.fill_polygon_box(points)
        mask[r0:r0 + inside.shape[0], c0:c0 + inside.shape[1]] = inside
        return mask

    def fill_polygon_box(self, points: list[tuple[float, float]]
                         ) -> tuple[int, int, BoolGrid]:
        """`fill_polygon` over the raster rows and columns the polygon spans only: the
        first row and column of that box and the mask over it (empty when the polygon has
        fewer than three points or lies off the raster)."""
        empty: BoolGrid = np.zeros((0, 0), dtype=bool)
        if len(points) < 3:
            return 0, 0, empty
        pts = np.asarray(points, dtype=float)
        xa, ya = pts[:, 0], pts[:, 1]
        xb, yb = np.roll(xa, -1), np.roll(ya, -1)
        rows, cols = self._grid.shape
        r0 = max(self.index(0.0, float(ya.min()))[0], 0)
        r1 = min(self.index(0.0, float(ya.max()))[0], rows - 1)
        b0 = max(self.index(float(xa.min()), 0.0)[1], 0)
        b1 = min(self.index(float(xa.max()), 0.0)[1], cols - 1)
        if r0 > r1 or b0 > b1:
            return 0, 0, empty
        mask = np.zeros((r1 - r0 + 1, b1 - b0 + 1), dtype=bool)
        for row in range(r0, r1 + 1):
            yc = self.y0 + (row + 0.5) * self.cell
            crossing = (ya <= yc) != (yb <= yc)
            if not crossing.any():
                continue
            xc = xa[crossing] + (yc - ya[crossing]) * (xb[crossing] - xa[crossing]) / (
                yb[crossing] - ya[crossing])
            xc.sort()
            for left, right in zip(xc[0::2], xc[1::2], strict=False):
                c0 = max(math.ceil((left - self.x0) / self.cell - 0.5), b0)
                c1 = min(math.floor((right - self.x0) / self.cell - 0.5), b1)
                if c0 <= c1:
                    mask[row - r0, c0 - b0:c1 - b0 + 1] = True
        return r0, b0, mask



def _capsules(xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64],
              ends: npt.NDArray[np.float64], limit: float) -> npt.NDArray[np.bool_]:
    """For k segments (ends: rows x0, y0, x1, y1) and the centres of their boxes' columns
    (xs, k x w) and rows (ys, k x h): which centres lie within limit of the segment (k x h
    x w). Each centre's nearest point of its segment is at u = clip(p . a / |a|^2, 0, 1),
    p the centre and a the segment from its start (u = 0 for a segment of length 0)."""
    x0, y0 = ends[:, 0:1], ends[:, 1:2]
    ax, ay = ends[:, 2:3] - x0, ends[:, 3:4] - y0
    length2 = ax * ax + ay * ay
    with np.errstate(over="ignore"):
        # (A segment too short for its square's reciprocal gets an infinite scale, as the
        # float division of one segment at a time gives it.)
        scale = np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0.0)
    px = xs - x0
    py = ys - y0
    u = (py * ay)[:, :, None] + (px * ax)[:, None, :]
    u *= scale[:, :, None]
    np.maximum(u, 0.0, out=u)
    np.minimum(u, 1.0, out=u)
    dx = u * ax[:, :, None]
    np.subtract(px[:, None, :], dx, out=dx)
    u *= ay[:, :, None]
    dy = np.subtract(py[:, :, None], u, out=u)
    dx *= dx
    dy *= dy
    dx += dy
    inside: npt.NDArray[np.bool_] = dx <= limit * limit
    return inside


def _capsule(px: npt.NDArray[np.float64], py: npt.NDArray[np.float64], ax: float, ay: float,
             scale: float, limit: float) -> BoolGrid:
    """`_capsules` for one segment (rows py against columns px)."""
    u = np.add.outer(py * ay, px * ax)
    u *= scale
    np.maximum(u, 0.0, out=u)
    np.minimum(u, 1.0, out=u)
    dx = u * ax
    np.subtract(px, dx, out=dx)
    u *= ay
    dy = np.subtract(py[:, None], u, out=u)
    dx *= dx
    dy *= dy
    dx += dy
    inside: BoolGrid = dx <= limit * limit
    return inside


def _axis_capsule(px: npt.NDArray[np.float64], py: npt.NDArray[np.float64], ax: float,
                  ay: float, scale: float, limit: float) -> BoolGrid:
    """`_capsule` for a segment along a raster axis (ax or ay zero, or both): u then
    depends on one axis only, and the other offset is the point's own (the zero term adds
    or subtracts a zero, which can only change the sign of a zero, never a square)."""
    if ay == 0.0:
        u = np.clip(px * ax * scale, 0.0, 1.0)
        across = px - u * ax
        dx2, dy2 = across * across, py * py
    else:
        u = np.clip(py * ay * scale, 0.0, 1.0)
        along = py - u * ay
        dx2, dy2 = px * px, along * along
    inside: BoolGrid = np.add.outer(dy2, dx2) <= limit * limit
    return inside
