"""Exact disc-versus-pixel geometry on a WorldMap: clearance, contact direction, free travel.

Obstacles are the occupied pixels, each a full closed square of side `resolution`, and
everything outside the image (judging-coverage.md). All work is done in pixel units
(u, v) = ((x - ox) / res, (y - oy) / res), in which pixel (ix, iy) is [ix, ix+1] x [iy, iy+1].

Speed comes from two precomputed grids: a per-pixel lower bound of the clearance (the exact
distance from the pixel's square to the nearest occupied square) lets free space be skipped
in O(1), and a mask of boundary pixels (occupied with a free 4-neighbour; the only squares a
disc coming from free space can touch first) limits the exact work to a small window.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.spatial import cKDTree

from btheta_daemon.sim.world import WorldMap

# Width of the occupied frame added around the image: outside the image is occupied, and the
# first outside square a disc inside the image can touch is always in this ring.
PAD = 1
# A square at most this far (pixels) beyond the radius counts as touched: contact computed in
# floating point lands within ~1e-12 px of the exact value.
TOUCH_EPS = 1e-9
# Moving along a touched square is allowed when the heading's component towards it is at most
# this (cosine); beyond it the motion is into the square.
INTO_COS = 1e-9
# Free-space skipping is only worth it for leaps of at least this many pixels.
MIN_LEAP = 0.25
# Exact work is done on pieces of the path, the first this long (pixels), each next one twice
# as long up to MAX_PIECE: short first pieces keep the window small for the simulator's short
# ticks, longer ones keep long straight moves (the executor's lanes) to a few windows.
PIECE = 4.0
MAX_PIECE = 64.0
# Below this many candidate squares plain Python beats numpy's per-call overhead (measured
# with tools/bench_judge.py's Clearance timings).
SMALL_SET = 48
# Moves up to this long (pixels) are a simulator tick: answered from a per-pixel cache of
# candidate squares (at 0.5 m/s a 15 ms tick is 7.5 mm, 0.3 px on the paper maps).
TICK_LENGTH = 1.0
# Entries per cache before it is emptied (a few lists of floats each).
CACHE_LIMIT = 200_000
# Relative distance from a limit within which two hypot implementations (each within an
# ulp of the true value, ~1e-16) might disagree on which side of it a length falls.
HYPOT_TIE = 1e-12
# Max offset from a pixel centre to any point of that pixel: sqrt(2)/2 px.
HALF_DIAG = math.sqrt(0.5)
# capped_distances asks a k-d tree for this many nearest square centres per point; a point
# whose K-th centre is within NEAREST_SLACK of its first (the nearest square might be
# further down the list: |p - centre| - HALF_DIAG <= distance <= |p - centre| - 1/2) is
# answered by the exact window search instead.
NEAREST_K = 12
NEAREST_SLACK = HALF_DIAG - 0.5 + 1e-9
# Window reach for distance(): with D the distance from the point's pixel centre to the nearest
# occupied centre, the clearance is at most D + HALF_DIAG - 1/2, so every square that can be
# nearest has a corner within D + 1.21 px of the point; 1.62 keeps a margin.
DIST_WINDOW_SLACK = 2 * HALF_DIAG + 0.21

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def boundary_squares(occupied: BoolArray) -> BoolArray:
    """Occupied pixels with a free 4-neighbour: the only squares an outside disc can touch
    first (the image padded by the caller so that its edge counts as occupied)."""
    free = ~occupied
    neighbour_free = np.zeros_like(occupied)
    neighbour_free[1:, :] |= free[:-1, :]
    neighbour_free[:-1, :] |= free[1:, :]
    neighbour_free[:, 1:] |= free[:, :-1]
    neighbour_free[:, :-1] |= free[:, 1:]
    return occupied & neighbour_free


def _square_distance(u: float, v: float, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance from (u, v) to each square [a, a+1] x [b, b+1]."""
    dx = np.maximum(np.maximum(a - u, u - a - 1.0), 0.0)
    dy = np.maximum(np.maximum(b - v, v - b - 1.0), 0.0)
    return np.hypot(dx, dy)


def _clip(p: float, lo: float, hi: float) -> float:
    """np.clip(p, lo, hi) for one float, the same comparisons in the same order."""
    low = p if p > lo else lo
    return low if low < hi else hi


def _hypot_within(dx: float, dy: float, limit: float) -> bool:
    """np.hypot(dx, dy) <= limit. math.hypot and numpy's differ in the last bit now and
    then, which can only matter right at the limit: there numpy decides."""
    d = math.hypot(dx, dy)
    if abs(d - limit) > HYPOT_TIE * limit:
        return d < limit
    return bool(np.hypot(dx, dy) <= limit)


def _slab(p: float, d: float, lo: float, hi: float) -> tuple[float, float]:
    """Parameter interval in which p + t*d lies in [lo, hi]."""
    if abs(d) < 1e-15:
        return (-math.inf, math.inf) if lo < p < hi else (math.inf, -math.inf)
    t0, t1 = (lo - p) / d, (hi - p) / d
    return (t0, t1) if t0 <= t1 else (t1, t0)


def _rect_entry(u: float, v: float, hx: float, hy: float,
                x0: float, x1: float, y0: float, y1: float) -> float:
    tx0, tx1 = _slab(u, hx, x0, x1)
    ty0, ty1 = _slab(v, hy, y0, y1)
    t_in, t_out = max(tx0, ty0), min(tx1, ty1)
    if t_in < t_out and t_out > 0.0:
        return max(t_in, 0.0)
    return math.inf


def _circle_entry(u: float, v: float, hx: float, hy: float,
                  cx: float, cy: float, r: float) -> float:
    wx, wy = u - cx, v - cy
    bq = wx * hx + wy * hy
    if bq >= 0.0:
        return math.inf
    disc = bq * bq - (wx * wx + wy * wy - r * r)
    if disc <= 0.0:
        return math.inf
    return max(-bq - math.sqrt(disc), 0.0)


def _contact_time(u: float, v: float, hx: float, hy: float, a: float, b: float,
                  r: float) -> float:
    """When a disc of radius r at (u, v) moving along unit (hx, hy) first touches the square
    [a, a+1] x [b, b+1]; 0 if it touches it now and moves into it, inf if it never does or
    moves along / away from a square it touches (convexity: it cannot come back)."""
    ex = a - u if u < a else (a + 1.0 - u if u > a + 1.0 else 0.0)
    ey = b - v if v < b else (b + 1.0 - v if v > b + 1.0 else 0.0)
    d0 = math.hypot(ex, ey)
    if d0 <= r + TOUCH_EPS:
        if d0 <= 1e-12 or (ex * hx + ey * hy) > INTO_COS * d0:
            return 0.0
        return math.inf
    # The disc hits the square when its centre enters the square grown by r (two crossing
    # rectangles and four corner circles), exactly at contact. A path that only grazes that
    # boundary (sliding along a wall, whatever the rounding) is no hit: at the touching point
    # it does not head into the square.
    t = _grown_entry(u, v, hx, hy, a, b, r)
    if t == math.inf:
        return t
    pu, pv = u + t * hx, v + t * hy
    ex, ey = min(max(pu, a), a + 1.0) - pu, min(max(pv, b), b + 1.0) - pv
    if (ex * hx + ey * hy) <= INTO_COS * math.hypot(ex, ey):
        return math.inf
    return t


def _grown_entry(u: float, v: float, hx: float, hy: float, a: float, b: float,
                 g: float) -> float:
    """When (u, v) + t (hx, hy) first enters the interior of square (a, b) grown by g."""
    t = min(_rect_entry(u, v, hx, hy, a - g, a + 1.0 + g, b, b + 1.0),
            _rect_entry(u, v, hx, hy, a, a + 1.0, b - g, b + 1.0 + g))
    for cx, cy in ((a, b), (a + 1.0, b), (a, b + 1.0), (a + 1.0, b + 1.0)):
        t = min(t, _circle_entry(u, v, hx, hy, cx, cy, g))
    return t


def _nearest_few(u: float, v: float, a_list: list[float], b_list: list[float]
                 ) -> tuple[float, float, float]:
    """(distance, qu, qv) to the nearest of a few squares, in plain Python (branches rather
    than min/max calls: this is the simulator's inner loop)."""
    best2, best_a, best_b = math.inf, u, v
    for a, b in zip(a_list, b_list, strict=True):
        dx = a - u if u < a else (u - a - 1.0 if u > a + 1.0 else 0.0)
        dy = b - v if v < b else (v - b - 1.0 if v > b + 1.0 else 0.0)
        d2 = dx * dx + dy * dy
        if d2 < best2:
            best2, best_a, best_b = d2, a, b
    if best2 == math.inf:
        return math.inf, u, v
    return (math.sqrt(best2), min(max(u, best_a), best_a + 1.0),
            min(max(v, best_b), best_b + 1.0))


def _first_contact_few(u: float, v: float, hx: float, hy: float, t0: float, t1: float,
                       r: float, a_list: list[float], b_list: list[float]) -> float:
    """Clearance._first_contact for a few candidates, in plain Python (cheaper than numpy
    below SMALL_SET squares); same filter and ordering, see there."""
    nx, ny = -hy, hx
    s0 = nx * u + ny * v
    n_off_lo, n_off_hi = min(nx, 0.0) + min(ny, 0.0), max(nx, 0.0) + max(ny, 0.0)
    h_off_lo, h_off_hi = min(hx, 0.0) + min(hy, 0.0), max(hx, 0.0) + max(hy, 0.0)
    th = hx * u + hy * v
    g = r - TOUCH_EPS
    kept: list[tuple[float, float, float]] = []
    for a, b in zip(a_list, b_list, strict=True):
        pn = nx * a + ny * b
        n_lo, n_hi = pn + n_off_lo, pn + n_off_hi
        if not n_lo - g < s0 < n_hi + g:
            continue
        along = hx * a + hy * b - th
        h_lo = along + h_off_lo
        if h_lo - r >= t1 or along + h_off_hi + r <= t0:
            continue
        gap = n_lo - s0 if s0 < n_lo else (s0 - n_hi if s0 > n_hi else 0.0)
        chord2 = r * r - gap * gap
        kept.append((h_lo - math.sqrt(chord2) if chord2 > 0.0 else h_lo, a, b))
    kept.sort()
    return _earliest_contact(u, v, hx, hy, r, kept)


def _earliest_contact(u: float, v: float, hx: float, hy: float, r: float,
                      candidates: Iterable[tuple[float, float, float]]) -> float:
    """The first contact time over (lower bound, a, b) squares sorted by their bound: stop
    once a bound exceeds the best exact time found (or contact is immediate)."""
    best = math.inf
    for lower, a, b in candidates:
        if lower >= best:
            break
        best = min(best, _contact_time(u, v, hx, hy, a, b, r))
        if best == 0.0:
            break
    return best


class Clearance:
    """Exact clearance queries for discs on one WorldMap (immutable, safe to share)."""

    def __init__(self, world: WorldMap) -> None:
        self.world = world
        self._res = world.resolution
        self._ox, self._oy = world.origin
        self._w, self._h = world.width_px, world.height_px
        occ = np.pad(world.occupied, PAD, constant_values=True)
        free = ~occ
        self._boundary = boundary_squares(occ)
        # Distance between pixel centres to the nearest occupied centre: sizes windows.
        self._centre_dist: FloatArray = ndimage.distance_transform_edt(free)
        # Exact distance from each pixel's square to the nearest occupied square: the EDT of
        # the occupied set grown by one pixel in 8-connectivity (square-to-square distance
        # is the centre distance with each axis offset shortened by one pixel).
        grown = ndimage.binary_dilation(occ, structure=np.ones((3, 3), dtype=bool))
        square_dist = ndimage.distance_transform_edt(~grown)
        square_dist[occ] = 0.0
        self._lower_grid: FloatArray = square_dist
        iy, ix = np.nonzero(self._boundary)
        # Lower-left corners (pixel units) of the boundary squares, for batch queries.
        self._corners: FloatArray = np.column_stack([ix - PAD, iy - PAD]).astype(np.float64)
        self._kdtree: cKDTree | None = None
        # Per-pixel candidate squares, filled on first use: the simulator's ticks come back
        # to the same few pixels many times.
        self._near_cache: dict[int, tuple[list[float], list[float]]] = {}
        self._tick_cache: dict[tuple[int, float], tuple[list[float], list[float]]] = {}
        self._reach_cache: dict[tuple[int, int, float], tuple[list[float], list[float]]] = {}
        self._lower: list[list[float]] = square_dist.tolist()

    # --- coordinates -------------------------------------------------------------------
    def _to_px(self, x: float, y: float) -> tuple[float, float]:
        return (x - self._ox) / self._res, (y - self._oy) / self._res

    def _inside(self, u: float, v: float) -> bool:
        return 0.0 <= u < self._w and 0.0 <= v < self._h

    @property
    def lower_grid(self) -> list[list[float]]:
        """lower_bound_px of every pixel, padded by PAD: row iy + PAD, column ix + PAD
        (shared, do not change it)."""
        return self._lower

    def lower_bound_px(self, u: float, v: float) -> float:
        """A lower bound of the clearance at pixel coordinates (u, v), in pixels."""
        if not self._inside(u, v):
            return 0.0
        return self._lower[int(v) + PAD][int(u) + PAD]

    def _candidates(self, u0: float, v0: float, u1: float, v1: float, reach: float
                    ) -> tuple[FloatArray, FloatArray]:
        """Lower-left corners (pixel units) of boundary squares that may lie within reach of
        the segment (u0, v0)-(u1, v1)."""
        ny, nx = self._boundary.shape
        i0 = max(math.floor(min(v0, v1) - reach) + PAD, 0)
        i1 = min(math.floor(max(v0, v1) + reach) + PAD + 1, ny)
        j0 = max(math.floor(min(u0, u1) - reach) + PAD, 0)
        j1 = min(math.floor(max(u0, u1) + reach) + PAD + 1, nx)
        if i0 >= i1 or j0 >= j1:
            empty = np.empty(0)
            return empty, empty
        iy, ix = np.nonzero(self._boundary[i0:i1, j0:j1])
        return (ix + (j0 - PAD)).astype(np.float64), (iy + (i0 - PAD)).astype(np.float64)

    # --- point queries -----------------------------------------------------------------
    def _nearest_px(self, u: float, v: float) -> tuple[float, float, float]:
        """(distance, qu, qv): the nearest point of an occupied square, pixel units."""
        if not self._inside(u, v):
            return 0.0, u, v
        ju, iv = int(u), int(v)
        if self.world.occupied[iv, ju]:
            return 0.0, u, v
        key = iv * self._w + ju
        cached = self._near_cache.get(key)
        if cached is None:
            # For any point of pixel c the clearance is at most m(c) + sqrt(2) (m: the exact
            # pixel-to-obstacle distance), so only squares that close to the pixel can be
            # nearest.
            limit = self._lower[iv + PAD][ju + PAD] + 2 * HALF_DIAG + 1e-9
            cached = self._near_pixel(ju, iv, limit)
            if len(self._near_cache) >= CACHE_LIMIT:
                self._near_cache.clear()
            self._near_cache[key] = cached
        return _nearest_few(u, v, *cached)

    def _near_pixel(self, ju: int, iv: int, limit: float) -> tuple[list[float], list[float]]:
        """Boundary squares within limit (pixels) of pixel (ju, iv)'s square."""
        a, b = self._candidates(ju + 0.5, iv + 0.5, ju + 0.5, iv + 0.5, limit + 1.0)
        gap_x = np.maximum(np.abs(a - ju) - 1.0, 0.0)
        gap_y = np.maximum(np.abs(b - iv) - 1.0, 0.0)
        near = np.hypot(gap_x, gap_y) <= limit
        return a[near].tolist(), b[near].tolist()

    def nearest_point(self, x: float, y: float) -> tuple[float, float, float]:
        """(distance, qx, qy): clearance in metres and the nearest obstacle point (map frame);
        the point itself with distance 0 when it lies in an obstacle or outside the map."""
        u, v = self._to_px(x, y)
        d, qu, qv = self._nearest_px(u, v)
        return d * self._res, self._ox + qu * self._res, self._oy + qv * self._res

    def contact_points(self, x: float, y: float, reach: float) -> list[tuple[float, float]]:
        """The nearest point of every occupied square within reach (metres) of (x, y), map
        frame: a disc wedged between two obstacles touches both, and its bumper feels any
        of them, not only the nearest."""
        u, v = self._to_px(x, y)
        limit = reach / self._res
        ox, oy, res = self._ox, self._oy, self._res
        points = []
        for a, b in zip(*self._reach_candidates(math.floor(u), math.floor(v), limit),
                        strict=True):
            qu, qv = _clip(u, a, a + 1.0), _clip(v, b, b + 1.0)
            if _hypot_within(qu - u, qv - v, limit):
                points.append((ox + qu * res, oy + qv * res))
        return points

    def _reach_candidates(self, ju: int, iv: int, limit: float
                          ) -> tuple[list[float], list[float]]:
        """Boundary squares within limit (pixels) of pixel (ju, iv), cached: a robot
        touching a wall asks about the same few pixels tick after tick."""
        key = (ju, iv, limit)
        cached = self._reach_cache.get(key)
        if cached is None:
            # A hair wider than any point of the pixel needs: the caller's test is exact.
            cached = self._near_pixel(ju, iv, limit + 1e-9)
            if len(self._reach_cache) >= CACHE_LIMIT:
                self._reach_cache.clear()
            self._reach_cache[key] = cached
        return cached

    def distance(self, x: float, y: float) -> float:
        """Distance in metres from (x, y) to the nearest occupied square (0 inside one)."""
        return self.nearest_point(x, y)[0]

    def contact_direction(self, x: float, y: float) -> tuple[float, float]:
        """Unit vector from (x, y) towards the nearest obstacle point. Inside an obstacle,
        the direction towards the centre of the pixel holding the point ((1, 0) at it)."""
        u, v = self._to_px(x, y)
        d, qu, qv = self._nearest_px(u, v)
        if d > 0.0:
            return (qu - u) / d, (qv - v) / d
        ex, ey = math.floor(u) + 0.5 - u, math.floor(v) + 0.5 - v
        norm = math.hypot(ex, ey)
        return (ex / norm, ey / norm) if norm > 0.0 else (1.0, 0.0)

    def is_valid(self, x: float, y: float, radius: float) -> bool:
        """True if a disc of that radius centred at (x, y) overlaps no occupied square
        (touching is allowed)."""
        u, v = self._to_px(x, y)
        r = radius / self._res
        if self.lower_bound_px(u, v) >= r:
            return True
        return self._nearest_px(u, v)[0] >= r - TOUCH_EPS

    def capped_distances(self, x: FloatArray, y: FloatArray, cap: float) -> FloatArray:
        """min(distance, cap) in metres at many points at once (exact; for the judge)."""
        u = (np.asarray(x, dtype=np.float64) - self._ox) / self._res
        v = (np.asarray(y, dtype=np.float64) - self._oy) / self._res
        c = cap / self._res
        out: FloatArray = np.full(u.shape, c, dtype=np.float64)
        inside = (u >= 0) & (u < self._w) & (v >= 0) & (v < self._h)
        iu = np.where(inside, np.floor(u), 0).astype(np.intp)
        iv = np.where(inside, np.floor(v), 0).astype(np.intp)
        blocked = ~inside | self.world.occupied[iv, iu]
        out[blocked] = 0.0
        todo = np.nonzero(~blocked & (self._lower_grid[iv + PAD, iu + PAD] < c))[0]
        if todo.size == 0 or self._corners.size == 0:
            return out * self._res
        # The K nearest boundary-square centres; the nearest square is among the centres
        # within (nearest centre distance) + NEAREST_SLACK (see DIST_WINDOW_SLACK), and none
        # beyond c + HALF_DIAG can be closer than c.
        dd, ii = self._tree().query(np.column_stack([u[todo], v[todo]]), k=NEAREST_K,
                                    distance_upper_bound=c + HALF_DIAG + 1e-9)
        found = np.isfinite(dd)
        corner = self._corners[np.where(found, ii, 0)]
        pu, pv = u[todo, None], v[todo, None]
        a, b = corner[..., 0], corner[..., 1]
        dx = np.maximum(np.maximum(a - pu, pu - a - 1.0), 0.0)
        dy = np.maximum(np.maximum(b - pv, pv - b - 1.0), 0.0)
        out[todo] = np.minimum(np.where(found, np.hypot(dx, dy), np.inf).min(axis=1), c)
        crowded = found[:, -1] & (dd[:, -1] <= dd[:, 0] + NEAREST_SLACK)
        for k in todo[crowded].tolist():
            out[k] = min(self._nearest_px(float(u[k]), float(v[k]))[0], c)
        return out * self._res

    def _tree(self) -> cKDTree:
        if self._kdtree is None:
            self._kdtree = cKDTree(self._corners + 0.5)
        return self._kdtree

    # --- motion ------------------------------------------------------------------------
    def free_travel(self, x: float, y: float, heading: float, distance: float,
                    radius: float) -> float:
        """How far (metres, <= distance) a disc of that radius at (x, y) can translate along
        heading before it touches an occupied square. 0 if it touches one now and heads into
        it (or its centre lies in an obstacle); moving along or away from a contact is free."""
        if distance <= 0.0:
            return 0.0
        u, v = self._to_px(x, y)
        if not self._inside(u, v) or self.world.occupied[int(v), int(u)]:
            return 0.0
        hx, hy = math.cos(heading), math.sin(heading)
        r = radius / self._res
        length = distance / self._res
        if length <= TICK_LENGTH and self.lower_bound_px(u, v) - r < MIN_LEAP:
            best = self._tick_contact(u, v, hx, hy, length, r)
            return best * self._res if best < length else distance
        t = 0.0
        best = math.inf
        piece = PIECE
        while True:
            pu, pv = u + t * hx, v + t * hy
            leap = self.lower_bound_px(pu, pv) - r
            if leap >= MIN_LEAP:
                t += leap
                if t >= min(best, length):
                    break
                continue
            t_end = min(t + piece, length)
            best = min(best, self._first_contact(u, v, hx, hy, t, t_end, r))
            if best <= t_end or t_end >= length:
                break
            t = t_end
            piece = min(2.0 * piece, MAX_PIECE)
        return min(best, length) * self._res if best < length else distance

    def _tick_contact(self, u: float, v: float, hx: float, hy: float, length: float,
                      r: float) -> float:
        """_first_contact for a move of at most TICK_LENGTH, from a per-pixel cache."""
        ju, iv = int(u), int(v)
        key = (iv * self._w + ju, r)
        cached = self._tick_cache.get(key)
        if cached is None:
            # The whole move stays within TICK_LENGTH of the pixel, so only squares within
            # r + TICK_LENGTH of the pixel's square can be touched.
            cached = self._near_pixel(ju, iv, r + TICK_LENGTH + 1e-9)
            if len(self._tick_cache) >= CACHE_LIMIT:
                self._tick_cache.clear()
            self._tick_cache[key] = cached
        return _first_contact_few(u, v, hx, hy, 0.0, length, r, *cached)

    def _first_contact(self, u: float, v: float, hx: float, hy: float, t0: float, t1: float,
                       r: float) -> float:
        """Earliest contact time (from (u, v)) with a square that the disc can first touch
        during the path piece [t0, t1]; inf if none."""
        a, b = self._candidates(u + t0 * hx, v + t0 * hy, u + t1 * hx, v + t1 * hy,
                                r + 2 * HALF_DIAG)
        if a.size == 0:
            return math.inf
        if a.size <= SMALL_SET:
            return _first_contact_few(u, v, hx, hy, t0, t1, r, a.tolist(), b.tolist())
        # Project each square on the path's normal n and on the heading h. The moving disc
        # enters a square's r-neighbourhood only if the path's line passes through it, i.e.
        # the line's offset lies strictly inside the square's n-interval grown by r; squares
        # merely grazed (sliding along a wall) drop out here at no cost.
        nx, ny = -hy, hx
        s0 = nx * u + ny * v
        pn = nx * a + ny * b
        n_lo = pn + (min(nx, 0.0) + min(ny, 0.0))
        n_hi = pn + (max(nx, 0.0) + max(ny, 0.0))
        along = hx * a + hy * b - (hx * u + hy * v)
        h_lo = along + (min(hx, 0.0) + min(hy, 0.0))
        h_hi = along + (max(hx, 0.0) + max(hy, 0.0))
        g = r - TOUCH_EPS
        keep = ((n_lo - g < s0) & (s0 < n_hi + g) & (h_lo - r < t1) & (h_hi + r > t0))
        if not keep.any():
            return math.inf
        # Lower bound of each kept square's contact time: its near face along h less the
        # half-chord of the disc at the square's lateral gap from the line.
        gap = np.maximum(np.maximum(n_lo[keep] - s0, s0 - n_hi[keep]), 0.0)
        bound = h_lo[keep] - np.sqrt(np.maximum(r * r - gap * gap, 0.0))
        order = np.argsort(bound)
        ka, kb, kbound = a[keep][order].tolist(), b[keep][order].tolist(), bound[order].tolist()
        return _earliest_contact(u, v, hx, hy, r, zip(kbound, ka, kb, strict=True))
