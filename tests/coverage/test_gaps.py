"""The unswept patches on the free side of the followed boundaries (coverage/gaps.py)."""

from __future__ import annotations

import numpy as np

from btheta_daemon.coverage.gaps import (
    SideCache,
    find_frontiers,
    find_gaps,
    obstacle_side,
    open_floor,
    square_floor,
)
from btheta_daemon.coverage.swept import SweptMap

D = 0.34
R = D / 2
# A square room's wall-following centre path, clockwise (LDBM keeps the wall on the left,
# so the obstacle lies outside the loop).
SIDE = 2.0
LOOP = [(0.0, 0.0), (0.0, SIDE), (SIDE, SIDE), (SIDE, 0.0)]


def _room_swept(sides: int = 4, skip: int | None = 3) -> SweptMap:
    """The loop's first sides swept, and lanes a diameter apart across the room but for
    one (skip)."""
    swept = SweptMap(D)
    for a, b in list(zip(LOOP, [*LOOP[1:], LOOP[0]], strict=True))[:sides]:
        swept.sweep(*a, *b)
    for k in range(1, 6):
        if k != skip:
            swept.sweep(k * D, 0.0, k * D, SIDE)
    return swept


def test_the_strip_a_missing_lane_leaves_is_one_patch_and_the_outside_none() -> None:
    swept = _room_swept()
    loops = [(LOOP, "ldbm")]
    gaps = find_gaps(swept, loops)
    assert len(gaps) == 1
    gap = gaps[0]
    # The strip between the lanes either side of the missing one, x in (2r, 4r) and y
    # within the band the loop swept: about (2 d - d) x (2 - d) = 0.34 x 1.66 m.
    area = gap.cells * swept.cell ** 2
    assert 0.3 * (SIDE - D) <= area <= 0.4 * (SIDE - D)
    xs, ys = gap.points[:, 0], gap.points[:, 1]
    assert xs.min() >= 2 * D - R and xs.max() <= 4 * D - R
    assert ys.min() >= R and ys.max() <= SIDE - R
    assert swept.index(*gap.target) in {swept.index(x, y) for x, y in gap.points}
    # The room's outside is the loop's obstacle side.
    side = obstacle_side(swept, loops)
    assert side[swept.index(SIDE + 1.0, 1.0)] and not side[swept.index(1.0, 1.0)]


def test_a_patch_open_to_the_unswept_outside_is_unbounded() -> None:
    """With the south side of the loop not swept, the strip runs out past the lanes' ends
    into the unswept floor round the room, which reaches the raster's edge: no patch."""
    assert find_gaps(_room_swept(sides=3), []) == []
    assert len(find_gaps(_room_swept(), [])) == 1
    # A closed loop bounds its free side by its obstacle side, swept or not.
    assert len(find_gaps(SweptMap(D), [(LOOP, "ldbm")])) == 1


def test_the_patches_do_not_depend_on_how_far_the_raster_has_grown() -> None:
    """Only the box round the swept floor is searched: a raster grown by a sweep far away
    (an isolated disc, unbounded around) holds the same patch, and the cache of filled
    polygons is rebuilt for the new raster geometry."""
    swept = _room_swept()
    loops = [(LOOP, "ldbm")]
    cache: SideCache = {}
    before = find_gaps(swept, loops, cache=cache)
    swept.sweep(40.0, 40.0, 40.0, 40.0)
    after = find_gaps(swept, loops, cache=cache)
    assert len(cache) == 2
    assert [(g.target, g.cells) for g in before] == [(g.target, g.cells) for g in after]
    assert all(np.allclose(a.points, b.points, rtol=0.0, atol=1e-9)
               for a, b in zip(before, after, strict=True))


def test_an_obstacle_inside_a_loop_is_left_out() -> None:
    """A counter-clockwise LDBM loop encloses its obstacle: the unswept inside is no patch,
    while the same path followed the other way round (RDBM) has it outside."""
    swept = SweptMap(D)
    ring = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    for a, b in zip(ring, [*ring[1:], ring[0]], strict=True):
        swept.sweep(*a, *b)
    assert find_gaps(swept, [(ring, "ldbm")]) == []
    inside = find_gaps(swept, [(ring, "rdbm")])
    assert len(inside) == 1
    assert inside[0].cells * swept.cell ** 2 >= (1.0 - D) ** 2 * 0.9


def test_a_square_holds_open_floor_only_off_the_swept_and_the_obstacle_side() -> None:
    """Where the missing lane's strip is, a square holds floor left to sweep; astride the
    loop at the north wall it holds obstacle and the swept band, nothing to sweep; with no
    loop known, the unswept outside counts as open."""
    swept = _room_swept()
    loops = [(LOOP, "ldbm")]
    strip = square_floor(swept, loops, 3 * D - R, 1.0, R)
    assert strip is not None and not strip.obstacle and len(strip.open_points) > 0
    assert np.all(np.abs(strip.open_points[:, 0] - (3 * D - R)) <= R)
    wall = square_floor(swept, loops, D, SIDE + R, R)
    assert wall is not None and wall.obstacle and len(wall.open_points) == 0
    unknown = square_floor(swept, [], D, SIDE + R, R)
    assert unknown is not None and not unknown.obstacle and len(unknown.open_points) > 0
    assert open_floor(swept, loops, 3 * D - R, 1.0)
    assert not open_floor(swept, loops, D, SIDE + R + 0.05)
    assert open_floor(swept, [], D, SIDE + R + 0.05)
    assert square_floor(swept, loops, 1000.0, 0.0, R) is None


def _nothing(points: np.ndarray, across: np.ndarray) -> np.ndarray:
    return np.zeros(len(points), dtype=bool)


def test_the_edge_of_floor_no_loop_bounds_is_a_frontier_unless_explained() -> None:
    """With no loop closed, the room's swept floor is edged all round by unswept floor: one
    frontier hugging the swept floor. Edge cells the robot touched something at are
    explained and split it; explained everywhere, none is left."""
    swept = _room_swept(skip=None)
    fronts = find_frontiers(swept, [], _nothing)
    assert len(fronts) == 1
    edge = fronts[0].points
    # Every edge cell is 4-adjacent to swept floor and lies outside the room's band.
    rows, cols = swept.indices(edge[:, 0], edge[:, 1])
    grid = swept.grid
    assert not grid[rows, cols].any()
    assert (grid[rows + 1, cols] | grid[rows - 1, cols] | grid[rows, cols + 1]
            | grid[rows, cols - 1]).all()
    # (the distance to the square the loop's path runs round)
    beyond = np.hypot(np.clip(-edge[:, 0], 0, None) + np.clip(edge[:, 0] - SIDE, 0, None),
                      np.clip(-edge[:, 1], 0, None) + np.clip(edge[:, 1] - SIDE, 0, None))
    assert (beyond >= R - swept.cell).all()
    # The west side explained (touched there): what is left runs round the other three.
    west = find_frontiers(swept, [], lambda p, _: p[:, 0] < 0.0)
    assert len(west) == 1 and west[0].points[:, 0].min() >= 0.0
    # Both the west and the east side: the north and south sides are frontiers apart.
    assert len(find_frontiers(swept, [], lambda p, _: (p[:, 0] < 0.0) | (p[:, 0] > SIDE))) == 2
    assert find_frontiers(swept, [], lambda p, _: np.ones(len(p), dtype=bool)) == []


def test_the_direction_across_an_edge_points_out_of_the_swept_floor() -> None:
    """What `explained` is given with each edge cell: the direction from the swept floor
    out across the edge (west on the room's west side, north on its north side...)."""
    seen: list[tuple[np.ndarray, np.ndarray]] = []

    def record(points: np.ndarray, across: np.ndarray) -> np.ndarray:
        seen.append((points, across))
        return np.zeros(len(points), dtype=bool)

    find_frontiers(_room_swept(skip=None), [], record)
    points, across = seen[0]
    mid = (np.abs(points[:, 0] - SIDE / 2) < SIDE / 4) | (np.abs(points[:, 1] - SIDE / 2)
                                                           < SIDE / 4)
    out = np.column_stack((np.cos(across), np.sin(across)))
    centre = points - SIDE / 2
    centre /= np.hypot(centre[:, 0], centre[:, 1])[:, None]
    # Along the middle of each side: straight out of the room.
    assert (np.sum(out[mid] * np.round(centre[mid]), axis=1) >= np.cos(np.radians(10))).all()


def test_a_closed_loop_leaves_no_frontier_and_small_ones_are_dropped() -> None:
    """The loop's obstacle side is no floor: no frontier round the room. A missing lane's
    strip is edged by swept floor the robot touched nothing at: a frontier inside, unless
    the strip is smaller than min_patch. An explained edge leaves a short frontier that
    min_cells drops."""
    swept = _room_swept(skip=None)
    assert find_frontiers(swept, [(LOOP, "ldbm")], _nothing) == []
    strip = find_frontiers(_room_swept(), [(LOOP, "ldbm")], _nothing)
    assert len(strip) == 1
    assert np.all(np.abs(strip[0].points[:, 0] - 3 * D) <= R)
    # The strip holds about 0.34 x 1.66 m, some 490 raster cells: a smaller patch than
    # min_patch has no frontier (the gap sweep drives onto it as it is).
    assert len(find_frontiers(_room_swept(), [(LOOP, "ldbm")], _nothing, min_patch=400)) == 1
    assert find_frontiers(_room_swept(), [(LOOP, "ldbm")], _nothing, min_patch=600) == []
    gap = np.array([-R - 0.01, 1.0])

    def all_but_a_bit(p: np.ndarray, across: np.ndarray) -> np.ndarray:
        far: np.ndarray = np.hypot(p[:, 0] - gap[0], p[:, 1] - gap[1]) > 0.05
        return far
    short = find_frontiers(swept, [], all_but_a_bit)
    assert len(short) == 1 and 1 <= short[0].cells <= 4
    assert find_frontiers(swept, [], all_but_a_bit, min_cells=5) == []
