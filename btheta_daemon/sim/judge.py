"""The coverage judge: how much of the area a disc robot can reach a trajectory swept.

Geometry of /work/shared/reference/judging-coverage.md, on a raster `fine` times finer than
the map whose cell centres are the sample points:
- valid centre: a point at distance >= r from every occupied square (exact, per sub-pixel
  offset, by dilating the map with the exact set of squares closer than r);
- accessible: the union of discs of radius r at the valid centres 8-connected to the start.
  Discs at the lattice's valid cells alone would stop up to a cell short of every wall (the
  valid region's edge falls between cells: ~5 % of a small room at 5 cm/px), so discs are
  also put on valid points found on the lattice edges leaving the component, within 1e-3
  cell of the exact edge. Against a 32x finer sampling this leaves ~0.2 % of the accessible
  cells out (slivers at sharp concave kinks of the valid region) and none in wrongly;
- covered: the fine-cell centres within r of the centre path (exact point-to-segment
  distance), also with r + allowance;
- coverage = |covered & accessible| / |accessible|; path length is the polyline's length;
  efficiency = accessible area / (2 r * path length).
Masks are indexed [iy, ix] with iy = 0 the bottom row, like WorldMap.occupied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.spatial import cKDTree

from btheta_daemon.sim.errors import JudgeError
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.world import WorldMap

BoolGrid = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]

# judging-coverage.md: "a raster at least 4x finer than the map"; 2 cm allowance for bumper
# give and side brush.
DEFAULT_FINE = 4
DEFAULT_ALLOWANCE = 0.02
# Tolerance (fine cells) on the disc radius when dilating valid centres and sweeping the path:
# a centre exactly r away counts as inside the disc.
RADIUS_EPS = 1e-9
# Cells (fine units) beyond the lattice dilation that an exact valid centre between lattice
# cells may still reach; the lattice misplaces the valid region's edge by at most ~1 cell.
BAND = 2.0
NEIGHBOURS = ((0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))
# Root finding for the valid region's edge on a lattice edge: at most this many steps, done
# once a valid point is within EDGE_TOLERANCE (fine cells) of the edge.
EDGE_ITERATIONS = 8
EDGE_TOLERANCE = 1e-3
# Rows (segment x raster row) handled per numpy batch when sweeping the path (~200 B each).
BATCH_ROWS = 1_000_000
# Consecutive path segments are merged when their directions differ by less than this
# (radians, as a cross product of unit vectors): straight driving sampled every tick.
COLLINEAR = 1e-9


@dataclass(frozen=True)
class CoverageReport:
    """Figures of one judged run (masks are for drawing; excluded from == and repr)."""

    coverage: float
    coverage_allowance: float
    accessible_m2: float
    covered_m2: float
    path_length_m: float
    path_length_d: float
    efficiency: float
    max_penetration_m: float
    radius: float
    fine: int
    allowance: float
    accessible: BoolGrid = field(repr=False, compare=False)
    covered: BoolGrid = field(repr=False, compare=False)


def fine_cell(world: WorldMap, fine: int) -> float:
    """Side of a fine raster cell in metres."""
    return world.resolution / fine


def _invalid_structure(sx: float, sy: float, r: float) -> BoolGrid:
    """Footprint (reflected, for ndimage.binary_dilation) of the squares at pixel offsets
    (da, db) closer than r (pixels) to the point (sx, sy) in pixel (0, 0)."""
    k = math.ceil(r) + 1
    d = np.arange(-k, k + 1, dtype=np.float64)
    dx = np.maximum(np.maximum(d - sx, sx - d - 1.0), 0.0)
    dy = np.maximum(np.maximum(d - sy, sy - d - 1.0), 0.0)
    near = dx[None, :] ** 2 + dy[:, None] ** 2 < r * r
    # binary_dilation lights p where input[p - s] is set; we need input[p + delta].
    return np.ascontiguousarray(near[::-1, ::-1])


def valid_centres(world: WorldMap, radius: float, fine: int = DEFAULT_FINE) -> BoolGrid:
    """Fine-cell centres whose distance to every occupied square is >= radius (exact)."""
    r = radius / world.resolution
    k = math.ceil(r) + 1
    occ = np.pad(world.occupied, k, constant_values=True)  # outside the image is occupied
    h, w = world.occupied.shape
    valid = np.empty((h * fine, w * fine), dtype=bool)
    for ky in range(fine):
        for kx in range(fine):
            structure = _invalid_structure((kx + 0.5) / fine, (ky + 0.5) / fine, r)
            invalid = ndimage.binary_dilation(occ, structure=structure)
            valid[ky::fine, kx::fine] = ~invalid[k:k + h, k:k + w]
    return valid


def _start_cell(valid: BoolGrid, world: WorldMap, start_xy: tuple[float, float],
                radius: float, fine: int) -> tuple[int, int]:
    """The fine cell of the start, snapped to the nearest valid centre within radius."""
    cell = fine_cell(world, fine)
    u = (start_xy[0] - world.origin[0]) / cell
    v = (start_xy[1] - world.origin[1]) / cell
    reach = math.ceil(radius / cell) + 1
    i0, j0 = max(math.floor(v) - reach, 0), max(math.floor(u) - reach, 0)
    window = valid[i0:math.floor(v) + reach + 1, j0:math.floor(u) + reach + 1]
    iy, ix = np.nonzero(window)
    if iy.size:
        d2 = (iy + i0 + 0.5 - v) ** 2 + (ix + j0 + 0.5 - u) ** 2
        k = int(np.argmin(d2))
        if d2[k] <= (radius / cell) ** 2:
            return int(iy[k]) + i0, int(ix[k]) + j0
    raise JudgeError(f"map {world.name}: start ({start_xy[0]:.3f}, {start_xy[1]:.3f}) is not "
                     f"within {radius} m of any place a disc of radius {radius} m fits")


def _fine_to_world(world: WorldMap, fine: int, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
    cell = fine_cell(world, fine)
    return world.origin[0] + xy[:, 0] * cell, world.origin[1] + xy[:, 1] * cell


def _edge_pairs(component: BoolGrid, valid: BoolGrid) -> tuple[FloatArray, FloatArray]:
    """Centres (fine units, x, y) of component cells and of their invalid 8-neighbours."""
    inside, outside = [], []
    for di, dj in NEIGHBOURS:
        h, w = component.shape
        a = component[max(-di, 0):h - max(di, 0), max(-dj, 0):w - max(dj, 0)]
        b = valid[max(di, 0):h - max(-di, 0), max(dj, 0):w - max(-dj, 0)]
        iy, ix = np.nonzero(a & ~b)
        iy, ix = iy + max(-di, 0), ix + max(-dj, 0)
        inside.append(np.column_stack([ix + 0.5, iy + 0.5]))
        outside.append(np.column_stack([ix + dj + 0.5, iy + di + 0.5]))
    return np.vstack(inside), np.vstack(outside)


def _boundary_points(world: WorldMap, component: BoolGrid, valid: BoolGrid, radius: float,
                     fine: int, clearance: Clearance) -> FloatArray:
    """Valid centres (fine units) on the edges from the component to invalid cells, within
    EDGE_TOLERANCE of the exact edge of the valid region.

    The lattice alone puts the valid region's edge up to a cell inside its exact place, which
    would drop a band of up to a cell from the accessible area along every wall (about 1 %
    on a paper map). Every point returned is checked valid, so accessible stays inside the
    exact set."""
    cv, ci = _edge_pairs(component, valid)
    if len(cv) == 0:
        return cv
    cell = fine_cell(world, fine)
    r_f = radius / cell
    cap = radius + 2 * cell

    def clear(xy: FloatArray) -> FloatArray:
        return clearance.capped_distances(*_fine_to_world(world, fine, xy), cap) / cell

    def clear_cells(xy: FloatArray) -> FloatArray:
        # Cells recur in several pairs: ask once per cell.
        key = np.floor(xy[:, 1]).astype(np.int64) * valid.shape[1] + np.floor(xy[:, 0])
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        return clear(xy[first])[inverse]

    # Illinois regula falsi on g(t) = clearance(cv + t (ci - cv)) - r over [0, 1]; t_lo
    # always stays valid. Exact in one step along a straight wall (g is linear there).
    step = ci - cv
    lo, hi = np.zeros(len(cv)), np.ones(len(cv))
    g_lo, g_hi = clear_cells(cv) - r_f, clear_cells(ci) - r_f
    side = np.zeros(len(cv), dtype=np.int8)
    todo = np.arange(len(cv))
    for _ in range(EDGE_ITERATIONS):
        t = (lo[todo] * g_hi[todo] - hi[todo] * g_lo[todo]) / (g_hi[todo] - g_lo[todo])
        g = clear(cv[todo] + t[:, None] * step[todo]) - r_f
        good = g >= -RADIUS_EPS
        up, down = todo[good], todo[~good]
        lo[up], g_lo[up] = t[good], np.maximum(g[good], 0.0)
        g_hi[up[side[up] == 1]] *= 0.5
        hi[down], g_hi[down] = t[~good], g[~good]
        g_lo[down[side[down] == -1]] *= 0.5
        side[up], side[down] = 1, -1
        todo = todo[~(good & (g <= EDGE_TOLERANCE))]
        if todo.size == 0:
            break
    return cv + lo[:, None] * step


def accessible_mask(world: WorldMap, start_xy: tuple[float, float], radius: float,
                    fine: int = DEFAULT_FINE, clearance: Clearance | None = None) -> BoolGrid:
    """Fine cells inside the union of discs at the valid centres 8-connected to the start.

    The start is snapped to the nearest valid fine-cell centre (within radius), since a
    trajectory's first point may sit a rounding error inside a contact. Discs are centred on
    the valid lattice cells and on valid points of the lattice edges leaving the component
    (see _boundary_points). Pure in its inputs: callers cache it per map, start, radius."""
    geometry = clearance if clearance is not None else Clearance(world)
    r_f = radius / fine_cell(world, fine)
    valid = valid_centres(world, radius, fine)
    si, sj = _start_cell(valid, world, start_xy, radius, fine)
    labels, _ = ndimage.label(valid, structure=np.ones((3, 3), dtype=bool))
    component: BoolGrid = labels == labels[si, sj]
    rows = np.nonzero(component.any(axis=1))[0]
    cols = np.nonzero(component.any(axis=0))[0]
    grow = math.ceil(r_f + BAND) + 1
    i0, i1 = max(rows[0] - grow, 0), min(rows[-1] + grow + 1, component.shape[0])
    j0, j1 = max(cols[0] - grow, 0), min(cols[-1] + grow + 1, component.shape[1])
    dist = ndimage.distance_transform_edt(~component[i0:i1, j0:j1])
    local = dist <= r_f + RADIUS_EPS
    iy, ix = np.nonzero(~local & (dist <= r_f + BAND))
    points = _boundary_points(world, component, valid, radius, fine, geometry)
    if iy.size and len(points):
        query = np.column_stack([ix + j0 + 0.5, iy + i0 + 0.5])
        near, _ = cKDTree(points).query(query, distance_upper_bound=r_f + RADIUS_EPS)
        hit = near <= r_f + RADIUS_EPS
        local[iy[hit], ix[hit]] = True
    accessible: BoolGrid = np.zeros_like(component)
    accessible[i0:i1, j0:j1] = local
    return accessible


def _simplify(points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Segments (starts, ends) of the polyline without repeated points, consecutive collinear
    segments merged (the union of discs along them is the same)."""
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(points[1:] != points[:-1], axis=1)
    pts = points[keep]
    if len(pts) == 1:
        return pts, pts
    seg = np.diff(pts, axis=0)
    unit = seg / np.hypot(seg[:, 0], seg[:, 1])[:, None]
    cross = unit[:-1, 0] * unit[1:, 1] - unit[:-1, 1] * unit[1:, 0]
    dot = np.einsum("ij,ij->i", unit[:-1], unit[1:])
    corner = np.ones(len(pts), dtype=bool)
    corner[1:-1] = (np.abs(cross) >= COLLINEAR) | (dot <= 0.0)
    pts = pts[corner]
    return pts[:-1], pts[1:]


def _row_spans(a: FloatArray, b: FloatArray, y: FloatArray, r: float
               ) -> tuple[FloatArray, FloatArray]:
    """[left, right] of the capsule {p : dist(p, segment ab) <= r} on each horizontal line y
    (one line per segment row; left > right where the line misses the capsule). The capsule
    is convex, so its cut is the hull of the cuts of its two end discs and its band."""
    left, right = np.full(y.shape, np.inf), np.full(y.shape, -np.inf)
    for end in (a, b):
        dy = y - end[:, 1]
        half = np.sqrt(np.maximum(r * r - dy * dy, 0.0))
        hit = np.abs(dy) <= r
        left = np.where(hit, np.minimum(left, end[:, 0] - half), left)
        right = np.where(hit, np.maximum(right, end[:, 0] + half), right)
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    ok = length > 0
    ux = np.where(ok, d[:, 0] / np.where(ok, length, 1.0), 1.0)
    uy = np.where(ok, d[:, 1] / np.where(ok, length, 1.0), 0.0)
    wy = y - a[:, 1]
    # Band: 0 <= (x - ax) ux + wy uy <= length and |(x - ax) uy - wy ux| <= r, each linear
    # in x; a zero coefficient makes its condition hold for all x or for none.
    lo, hi = np.full(y.shape, -np.inf), np.full(y.shape, np.inf)
    for coef, c0, c_lo, c_hi in ((ux, wy * uy, 0.0, length), (uy, -wy * ux, -r, r)):
        safe = np.where(coef == 0.0, 1.0, coef)
        t1, t2 = (c_lo - c0) / safe, (c_hi - c0) / safe
        flat_ok = (c0 >= c_lo) & (c0 <= c_hi)
        lo = np.maximum(lo, np.where(coef == 0.0, np.where(flat_ok, -np.inf, np.inf),
                                     np.minimum(t1, t2)))
        hi = np.minimum(hi, np.where(coef == 0.0, np.where(flat_ok, np.inf, -np.inf),
                                     np.maximum(t1, t2)))
    band = ok & (lo <= hi)
    left = np.where(band, np.minimum(left, a[:, 0] + lo), left)
    right = np.where(band, np.maximum(right, a[:, 0] + hi), right)
    return left, right


def _sweep_spans(out: list[BoolGrid], starts: FloatArray, ends: FloatArray,
                 radii: list[float]) -> None:
    """Mark in each out[k] the cells whose centre is within radii[k] of a segment, row by
    row: each segment's capsule cuts every row in one span of cells, accumulated in a
    difference array (fine-cell units, cell (i, j) centred at (j + .5, i + .5))."""
    n_rows, n_cols = out[0].shape
    rmax = max(radii)
    i0 = np.clip(np.ceil(np.minimum(starts[:, 1], ends[:, 1]) - rmax - 0.5), 0, n_rows)
    i1 = np.clip(np.floor(np.maximum(starts[:, 1], ends[:, 1]) + rmax - 0.5), -1, n_rows - 1)
    count = np.maximum(i1 - i0 + 1, 0).astype(np.intp)
    diffs = [np.zeros((n_rows, n_cols + 1), dtype=np.int32) for _ in radii]
    bounds = np.concatenate([[0], np.cumsum(count)])
    per_batch = max(1, int(BATCH_ROWS))
    seg_lo = 0
    while seg_lo < len(starts):
        seg_hi = int(np.searchsorted(bounds, bounds[seg_lo] + per_batch, side="right")) - 1
        seg_hi = min(max(seg_hi, seg_lo + 1), len(starts))
        part = slice(seg_lo, seg_hi)
        seg = np.repeat(np.arange(seg_hi - seg_lo), count[part])
        first = np.repeat(np.cumsum(count[part]) - count[part], count[part])
        rows = (i0[part][seg] + (np.arange(seg.size) - first)).astype(np.intp)
        a, b = starts[part][seg], ends[part][seg]
        for diff, r in zip(diffs, radii, strict=True):
            left, right = _row_spans(a, b, rows + 0.5, r + RADIUS_EPS)
            j_lo = np.clip(np.ceil(left - 0.5), 0, n_cols).astype(np.intp)
            j_hi = np.clip(np.floor(right - 0.5) + 1, 0, n_cols).astype(np.intp)
            keep = j_lo < j_hi
            # np.add.at(diff, (rows, j), +-1) as two counts of the flat indices (the same
            # integers, several times faster).
            flat, base = diff.reshape(-1), rows[keep] * (n_cols + 1)
            flat += np.bincount(base + j_lo[keep], minlength=flat.size).astype(np.int32)
            flat -= np.bincount(base + j_hi[keep], minlength=flat.size).astype(np.int32)
        seg_lo = seg_hi
    for grid, diff in zip(out, diffs, strict=True):
        grid |= np.cumsum(diff, axis=1)[:, :n_cols] > 0


def swept_masks(shape: tuple[int, int], points: FloatArray, radii: list[float]
                ) -> list[BoolGrid]:
    """For each radius (fine cells), the cells whose centre lies within it of the polyline
    through points (fine-cell units, (N, 2) as x, y)."""
    out = [np.zeros(shape, dtype=bool) for _ in radii]
    _sweep_spans(out, *_simplify(points), radii)
    return out


def max_penetration(world: WorldMap, trajectory_xy: FloatArray, radius: float,
                    clearance: Clearance | None = None) -> float:
    """Worst depth (m) by which the disc entered an obstacle along the trajectory, the path
    sampled at least every quarter of a fine cell between its points."""
    step = fine_cell(world, DEFAULT_FINE) / 4
    seg = np.diff(trajectory_xy, axis=0)
    count = np.maximum(np.ceil(np.hypot(*seg.T) / step), 1).astype(np.intp)
    idx = np.repeat(np.arange(len(seg)), count)
    frac = (np.arange(idx.size) - np.repeat(np.cumsum(count) - count, count)) / count[idx]
    samples = np.vstack([trajectory_xy[idx] + frac[:, None] * seg[idx], trajectory_xy[-1:]])
    geometry = clearance if clearance is not None else Clearance(world)
    free = geometry.capped_distances(samples[:, 0], samples[:, 1], radius)
    return float(max(radius - float(free.min()), 0.0))


def _trajectory(world: WorldMap, trajectory_xy: npt.ArrayLike) -> FloatArray:
    traj = np.asarray(trajectory_xy, dtype=np.float64)
    if traj.ndim != 2 or traj.shape[1] != 2 or len(traj) == 0:
        raise JudgeError(f"map {world.name}: trajectory must be an (N, 2) array of x, y "
                         f"metres with N >= 1, got shape {traj.shape}")
    if not np.all(np.isfinite(traj)):
        raise JudgeError(f"map {world.name}: trajectory holds non-finite coordinates")
    return traj


def judge(world: WorldMap, trajectory_xy: npt.ArrayLike, start_xy: tuple[float, float],
          radius: float, fine: int = DEFAULT_FINE, allowance: float = DEFAULT_ALLOWANCE,
          accessible: BoolGrid | None = None, clearance: Clearance | None = None
          ) -> CoverageReport:
    """Judge a true centre trajectory (metres, map frame) of a disc of that radius.

    `accessible` may be a cached accessible_mask(world, start_xy, radius, fine) and
    `clearance` a cached Clearance(world)."""
    if fine < 1 or radius <= 0 or allowance < 0:
        raise JudgeError(f"map {world.name}: need fine >= 1, radius > 0 and allowance >= 0, "
                         f"got {fine}, {radius}, {allowance}")
    traj = _trajectory(world, trajectory_xy)
    cell = fine_cell(world, fine)
    if accessible is None:
        accessible = accessible_mask(world, start_xy, radius, fine, clearance)
    elif accessible.shape != (world.height_px * fine, world.width_px * fine):
        raise JudgeError(f"map {world.name}: accessible mask has shape {accessible.shape}, "
                         f"not the {fine}x raster of the map")
    points = (traj - np.asarray(world.origin)) / cell
    covered, covered_allowance = swept_masks(
        accessible.shape, points, [radius / cell, (radius + allowance) / cell])
    n_access = int(accessible.sum())
    n_covered = int((covered & accessible).sum())
    n_allowance = int((covered_allowance & accessible).sum())
    length = float(np.hypot(*np.diff(traj, axis=0).T).sum())
    area = n_access * cell * cell
    return CoverageReport(
        coverage=n_covered / n_access, coverage_allowance=n_allowance / n_access,
        accessible_m2=area, covered_m2=n_covered * cell * cell, path_length_m=length,
        path_length_d=length / (2 * radius),
        efficiency=area / (2 * radius * length) if length > 0 else 0.0,
        max_penetration_m=max_penetration(world, traj, radius, clearance),
        radius=radius, fine=fine, allowance=allowance, accessible=accessible,
        covered=covered)
