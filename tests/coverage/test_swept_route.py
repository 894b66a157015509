"""Shortcuts over swept floor onto a way in along a followed boundary (swept_route.py)."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.coverage.swept_route import (
    JOIN_CELLS,
    STEPS,
    Reach,
    clear_cells,
    reach,
    room_limit,
    search_mask,
    shortcut,
    strict_mask,
    way_back,
)

D = 0.34
R = D / 2


def _length(start: tuple[float, float], route: list[tuple[float, float]]) -> float:
    return sum(math.dist(a, b) for a, b in pairwise([start, *route]))


def _open_floor(swept: SweptMap, width: float, height: float) -> None:
    """Lanes half a diameter apart over [0, width] x [0, height]: all of it swept."""
    y = 0.0
    while y <= height:
        swept.sweep(0.0, y, width, y)
        y += D / 2


def _detour() -> list[tuple[float, float]]:
    """A way round three sides of the open floor to a point beside the start."""
    return [(0.0, 0.0), (0.0, 2.0), (2.0, 2.0), (2.0, 0.3)]


def test_the_way_in_is_joined_over_swept_floor_and_stays_on_it() -> None:
    swept = SweptMap(D)
    _open_floor(swept, 2.0, 2.0)
    mask = strict_mask(swept, R)
    start = (1.0, 1.0)
    route = _detour()
    length, way = shortcut(reach(swept, mask, start), start, route)
    assert length < _length(start, route) - 2.0
    assert way[-1] == route[-1]
    assert math.isclose(length, _length(start, way), rel_tol=0.05)
    # Every point of the new way before the join lies where the disc fits in swept floor.
    joined = next(k for k, p in enumerate(way) if p in route)
    for x, y in way[:joined]:
        row, col = swept.index(x, y)
        assert mask[row, col]


def test_without_swept_floor_the_route_is_kept() -> None:
    swept = SweptMap(D)
    swept.sweep(0.0, 0.0, 0.0, 2.0)
    mask = strict_mask(swept, R)
    start = (1.0, 1.0)
    route = _detour()
    length, way = shortcut(reach(swept, mask, start), start, route)
    assert way == route
    assert math.isclose(length, _length(start, route))


def test_the_way_back_from_a_wall_contact_leaves_the_route_over_swept_floor() -> None:
    """The robot touches a wall at y = 0 (no raster cell beside it has room to spare): it
    follows its route until swept floor is beside it, then cuts across to the end."""
    swept = SweptMap(D)
    y = R
    while y <= 2.0:
        swept.sweep(0.0, y, 2.0, y)
        y += D / 2
    here = (2.0, R)
    route = [(2.0, 1.0), (2.0, 2.0), (0.0, 2.0), (0.0, 1.0), (0.2, R)]
    way = way_back(swept, R, here, route)
    assert way[0] == route[0]
    assert way[-1] == route[-1]
    assert _length(here, way) < _length(here, route) - 2.0


def _edt_mask(crop: npt.NDArray[np.bool_], room: float, cell: float) -> npt.NDArray[np.bool_]:
    """The clearance test by a Euclidean distance transform (the crop padded unswept)."""
    clear = ndimage.distance_transform_edt(np.pad(crop, 1))[1:-1, 1:-1] * cell
    out: npt.NDArray[np.bool_] = clear >= room
    return out


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=1, max_value=40), st.integers(min_value=1, max_value=40),
       st.floats(min_value=0.0, max_value=0.4), st.integers(min_value=0, max_value=2**32 - 1),
       st.sampled_from([0.034, 0.017, 0.05, 0.0340001]),
       st.floats(min_value=0.5, max_value=1.0))
def test_clear_cells_is_the_distance_transform_test(rows: int, cols: int, radius: float,
                                                    seed: int, cell: float,
                                                    density: float) -> None:
    crop = np.random.default_rng(seed).random((rows, cols)) < density
    room = radius + cell
    limit = room_limit(room, cell)
    assert math.sqrt(limit) * cell >= room
    assert limit == 0 or math.sqrt(limit - 1) * cell < room
    assert (clear_cells(crop, limit) == _edt_mask(crop, room, cell)).all()


def _plain_search(mask: npt.NDArray[np.bool_], start: tuple[int, int],
                  factor: np.ndarray | None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The search over a graph built edge list by edge list (COO, converted by scipy)."""
    rows, cols = mask.shape
    index = np.full(mask.shape, -1, dtype=np.int64)
    flat = np.flatnonzero(mask)
    index.ravel()[flat] = np.arange(flat.size)
    r, c = flat // cols, flat % cols
    src, dst, weight = [], [], []
    for dr, dc, w in STEPS:
        rr, cc = r + dr, c + dc
        ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        to = np.full(flat.size, -1, dtype=np.int64)
        to[ok] = index[rr[ok], cc[ok]]
        keep = to >= 0
        src.append(np.arange(flat.size)[keep])
        dst.append(to[keep])
        if factor is None:
            weight.append(np.full(int(keep.sum()), w))
        else:
            ends = factor.ravel()[flat]
            weight.append(w * 0.5 * (ends[keep] + ends[to[keep]]))
    graph = csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
                       shape=(flat.size, flat.size))
    dist, pred = dijkstra(graph, indices=int(index[start]), return_predecessors=True)
    return index, r, c, dist, pred


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=1, max_value=30), st.integers(min_value=1, max_value=30),
       st.integers(min_value=0, max_value=2**32 - 1), st.booleans())
def test_search_mask_matches_the_search_over_an_edge_list_graph(
        rows: int, cols: int, seed: int, weighted: bool) -> None:
    """Same distances and the same predecessors (ties included: the grid's are many)."""
    rng = np.random.default_rng(seed)
    mask = rng.random((rows, cols)) < 0.8
    start = (int(rng.integers(rows)), int(rng.integers(cols)))
    mask[start] = True
    factor = 1.0 + 2.0 * rng.integers(0, 4, size=mask.shape) / 3.0 if weighted else None
    for got, want in zip(search_mask(mask, start, factor), _plain_search(mask, start, factor),
                         strict=True):
        assert got.shape == want.shape
        assert (got == want).all()


def _plain_join(found: Reach, route: list[tuple[float, float]], rest: np.ndarray
                ) -> tuple[float, int, int] | None:
    """shortcut's join, one offset at a time: (total, route vertex, mask node)."""
    swept = found.swept
    rows, cols = found.mask.shape
    pts = np.asarray(route, dtype=float)
    vr, vc = swept.indices(pts[:, 0], pts[:, 1])
    best: tuple[float, int, int] | None = None
    for dr in range(-JOIN_CELLS, JOIN_CELLS + 1):
        for dc in range(-JOIN_CELLS, JOIN_CELLS + 1):
            rr, cc = vr + dr, vc + dc
            ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            node = np.full(len(pts), -1, dtype=np.int64)
            node[ok] = found.index[rr[ok], cc[ok]]
            ok = node >= 0
            there = np.full(len(pts), np.inf)
            there[ok] = found.dist[node[ok]]
            hop = np.hypot(swept.x0 + (cc + 0.5) * swept.cell - pts[:, 0],
                           swept.y0 + (rr + 0.5) * swept.cell - pts[:, 1])
            total = there * swept.cell + hop + rest
            k = int(np.argmin(total))
            if math.isfinite(total[k]) and (best is None or total[k] < best[0]):
                best = (float(total[k]), k, int(node[k]))
    return best


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_the_join_is_the_first_best_of_the_offsets_tried_one_by_one(seed: int) -> None:
    rng = np.random.default_rng(seed)
    swept = SweptMap(D)
    _open_floor(swept, 2.0, 2.0)
    # Vertices on cell centres and edges too, where offsets tie.
    route = [(float(x), float(y)) for x, y in
             np.round(rng.uniform(-0.5, 2.5, size=(int(rng.integers(1, 12)), 2)) / 0.017)
             * 0.017]
    start = (1.0, 1.0)
    found = reach(swept, strict_mask(swept, R), start)
    assert found is not None
    rest = np.cumsum([0.0, *(math.dist(a, b) for a, b in pairwise(route))])
    rest = rest[-1] - rest
    best = _plain_join(found, route, rest)
    length, way = shortcut(found, start, route)
    plain = math.dist(start, route[0]) + float(rest[0])
    if best is None or best[0] >= plain:
        assert (length, way) == (plain, route)
    else:
        assert length == best[0]
        assert way[-(len(route) - best[1]):] == route[best[1]:]


def _plain_way_back(swept: SweptMap, radius: float, here: tuple[float, float],
                    route: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """way_back with the mask dilated over the whole raster first."""
    if len(route) < 2:
        return route
    mask = strict_mask(swept, radius, here, _length(here, route))
    rows, cols = mask.shape
    width = 2 * JOIN_CELLS + 1
    beside = ndimage.binary_dilation(mask, structure=np.ones((width, width), dtype=bool))
    for i, (x, y) in enumerate(route[:-1]):
        vr, vc = swept.index(x, y)
        if not (0 <= vr < rows and 0 <= vc < cols) or not beside[vr, vc]:
            continue
        r0, c0 = max(vr - JOIN_CELLS, 0), max(vc - JOIN_CELLS, 0)
        wr, wc = np.nonzero(mask[r0:vr + JOIN_CELLS + 1, c0:vc + JOIN_CELLS + 1])
        cells = [(int(a) + r0, int(b) + c0) for a, b in zip(wr, wc, strict=True)]
        leave = swept.centre(*min(cells, key=lambda rc: math.dist(swept.centre(*rc), (x, y))))
        rest = route[i + 1:]
        length, tail = shortcut(reach(swept, mask, leave), leave, rest)
        if length >= _length(route[i], rest) - 1e-9:
            return route
        return [*route[:i + 1], leave, *tail]
    return route


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_the_way_back_leaves_where_the_dilated_mask_says(seed: int) -> None:
    rng = np.random.default_rng(seed)
    swept = SweptMap(D)
    width, height = rng.uniform(1.0, 3.0, 2)
    _open_floor(swept, float(width), float(height))
    route = [(float(x), float(y)) for x, y in rng.uniform(-0.5, 3.5, (int(rng.integers(1, 20)), 2))]
    here = (float(rng.uniform(0.0, width)), float(rng.uniform(0.0, height)))
    assert way_back(swept, R, here, route) == _plain_way_back(swept, R, here, route)
