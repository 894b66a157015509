"""The gap sweep's helpers: the bounding-box test (a path is skipped without measuring when
its box lies beyond the limit from the gap's), the run of a path's vertices a way in along
it takes, with its length, the reuse of searches, the anchor cell, and which frontier edge
points the robot's contacts explain."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from btheta_daemon.coverage.boundary_run import BoundaryMemory
from btheta_daemon.coverage.gap_sweep import (
    CONTACT_CLEAR_RADII,
    CONTACT_FACING,
    GAP_ANCHOR_CELLS,
    GapSweep,
    _reachable,
)
from btheta_daemon.coverage.gaps import Gap
from btheta_daemon.coverage.model_m import ModelM
from btheta_daemon.coverage.path_memo import PathMemo, box, box_gap, run_of, until, until_count
from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.coverage.swept_route import reach, shortcut, strict_mask, way_length


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_no_two_points_lie_nearer_than_their_boxes_gap(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 20)), 2))
    b = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 20)), 2)) + rng.uniform(-3.0, 3.0, 2)
    gap = box_gap(box(a), box(b))
    assert gap >= 0.0
    nearest = float(np.min(np.hypot(a[:, None, 0] - b[None, :, 0],
                                    a[:, None, 1] - b[None, :, 1])))
    assert nearest >= gap
    # A box gap is a gap along x or y between a point of each set.
    assert gap == 0.0 or any(math_gap == gap for math_gap in (
        float(a[:, 0].min() - b[:, 0].max()), float(b[:, 0].min() - a[:, 0].max()),
        float(a[:, 1].min() - b[:, 1].max()), float(b[:, 1].min() - a[:, 1].max())))


def _plain_until(points: list[tuple[float, float]], near: list[bool], start: int, way: int,
                 cyclic: bool) -> list[tuple[float, float]]:
    """Vertex by vertex from start until a near one (an open path may run off its end)."""
    out = []
    n = len(points)
    k = start
    for _ in range(n):
        out.append(points[k])
        if near[k]:
            return out
        k += way
        if not cyclic and not 0 <= k < n:
            return []
        k %= n
    return out


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_a_way_in_is_the_run_of_vertices_to_the_first_near_one(data: st.DataObject) -> None:
    points = data.draw(st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
                                min_size=1, max_size=25))
    near = data.draw(st.lists(st.booleans(), min_size=len(points), max_size=len(points)))
    start = data.draw(st.integers(0, len(points) - 1))
    way = data.draw(st.sampled_from([1, -1]))
    cyclic = data.draw(st.booleans())
    count = until_count(np.asarray(near), start, way, cyclic)
    want = _plain_until(points, near, start, way, cyclic)
    assert run_of(points, start, way, count) == want
    assert until(points, np.asarray(near), start, way, cyclic) == want
    if want:
        # Its length from the path's segment lengths, summed as way_length sums it.
        home = data.draw(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)))
        segments = run_of(PathMemo().segments(points), start if way == 1 else start - 1, way,
                        count - 1)
        assert sum([math.dist(home, want[0]), *segments]) == way_length(home, want)


def _floor(swept: SweptMap, width: float, height: float) -> None:
    y = 0.0
    while y <= height:
        swept.sweep(0.0, y, width, y)
        y += 0.17


def test_a_search_over_swept_floor_is_reused_only_for_the_same_start_and_mask() -> None:
    swept = SweptMap(0.34)
    _floor(swept, 2.0, 2.0)
    planner = SimpleNamespace(robot=SimpleNamespace(swept=swept,
                                                    params=SimpleNamespace(radius=0.17)))
    sweep = GapSweep(planner)  # type: ignore[arg-type]
    start = (1.0, 1.0)
    first = sweep._reach_over_swept(start, 3.0)
    # A larger box holds the same swept floor: the same mask, the same search.
    assert sweep._reach_over_swept(start, 4.0) is first
    assert sweep._reach_over_swept((1.0, 0.9), 3.0) is not first
    route = [(0.0, 0.0), (0.0, 2.0), (2.0, 2.0), (2.0, 0.3)]
    assert sweep._shortcut(first, start, route) == shortcut(first, start, route)
    assert sweep._shortcut(first, start, route) == shortcut(first, start, route)
    # More floor swept: a new mask, a new search, its answer as found afresh.
    _floor(swept, 4.0, 2.0)
    again = sweep._reach_over_swept(start, 3.0)
    assert again is not first and again is not None and first is not None
    fresh = reach(swept, strict_mask(swept, 0.17, start, 3.0), start)
    assert fresh is not None
    assert (again.dist == fresh.dist).all() and (again.pred == fresh.pred).all()
    assert sweep._shortcut(again, start, route) == shortcut(fresh, start, route)


def _plain_reachable(model: ModelM, start: tuple[int, int]) -> set[tuple[int, int]]:
    seen = {start}
    todo = [start]
    while todo:
        i, j = todo.pop()
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                nb = (i + di, j + dj)
                if nb not in seen and nb in model.covered:
                    seen.add(nb)
                    todo.append(nb)
    return seen


@settings(max_examples=60, deadline=None)
@given(st.sets(st.tuples(st.integers(-8, 8), st.integers(-6, 6)), max_size=80),
       st.tuples(st.integers(-9, 9), st.integers(-7, 7)))
def test_the_reachable_cells_are_the_8_connected_part_of_m_round_the_start(
        covered: set[tuple[int, int]], start: tuple[int, int]) -> None:
    model = ModelM(0.34)
    for cell in sorted(covered):
        model.add(cell)
    assert _reachable(model, start) == _plain_reachable(model, start)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1), st.booleans())
def test_the_anchor_is_the_first_nearest_cell_over_all_cells(seed: int, snapped: bool
                                                             ) -> None:
    """Cells beyond the limit of the gap's box are left out of the search: the anchor is
    still the first of the cells nearest to the gap (within the limit), aimed at the gap
    point the whole search would aim at."""
    rng = np.random.default_rng(seed)
    size = 0.34
    cells = np.round(rng.uniform(-5.0, 5.0, (int(rng.integers(1, 300)), 2)) / size) * size
    points = rng.uniform(-6.0, 6.0, 2) + rng.uniform(-0.3, 0.3, (int(rng.integers(1, 40)), 2))
    if snapped:
        points = np.round(points / 0.034) * 0.034 + 0.017
    reach_cells = [(i, -i) for i in range(len(cells))]
    sweep = GapSweep(SimpleNamespace(robot=SimpleNamespace(  # type: ignore[arg-type]
        m=SimpleNamespace(cell_size=size))))
    got = sweep._anchor(Gap((0.0, 0.0), len(points), points), reach_cells, cKDTree(cells))
    dist, idx = cKDTree(points).query(cells, k=1)
    k = int(np.argmin(dist))
    if dist[k] > GAP_ANCHOR_CELLS * size:
        assert got is None
    else:
        assert got is not None
        assert got[0] == reach_cells[k]
        assert got[1].target == (float(points[idx[k], 0]), float(points[idx[k], 1]))


def _explained_by_contact(contacts: list[tuple[float, float, float]], point: np.ndarray,
                          across: float, radius: float) -> bool:
    """The rule for one edge point, written plainly: some contact within a radius whose
    direction is within CONTACT_FACING of the direction across the edge."""
    return any(math.dist((cx, cy), point) <= CONTACT_CLEAR_RADII * radius
               and abs(math.remainder(toward - across, math.tau)) <= CONTACT_FACING
               for cx, cy, toward in contacts)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_edge_points_are_explained_by_the_contacts_made_so_far(seed: int) -> None:
    """The contacts' index is built once and again only after contacts were added: a
    second question after more bumps sees them too."""
    rng = np.random.default_rng(seed)
    radius = 0.17
    robot = SimpleNamespace(contacts=[], params=SimpleNamespace(radius=radius))
    planner = SimpleNamespace(robot=robot,
                              mover=SimpleNamespace(memory=BoundaryMemory(radius)))
    sweep = GapSweep(planner)  # type: ignore[arg-type]
    points = rng.uniform(-1.0, 1.0, (int(rng.integers(1, 40)), 2))
    across = rng.uniform(-math.pi, math.pi, len(points))
    assert not sweep._explained(points, across).any()
    for _ in range(3):
        for _ in range(int(rng.integers(1, 15))):
            x, y = rng.uniform(-1.2, 1.2, 2)
            robot.contacts.append((float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
        got = sweep._explained(points, across)
        want = [_explained_by_contact(robot.contacts, p, float(a), radius)
                for p, a in zip(points, across, strict=True)]
        assert got.tolist() == want
