"""Clearance against brute force: exact distance, contact direction, free travel of a disc."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.sim.geometry import Clearance, boundary_squares
from btheta_daemon.sim.world import WorldMap

RES = 0.05
ORIGIN = (-0.4, 0.3)


def brute_nearest(world: WorldMap, x: float, y: float) -> tuple[float, float, float]:
    """Distance to every occupied square, the image padded with a wide occupied frame."""
    if not world.contains(x, y):
        return 0.0, x, y
    pad = 3
    occ = np.pad(world.occupied, pad, constant_values=True)
    iy, ix = np.nonzero(occ)
    a = world.origin[0] + (ix - pad) * world.resolution
    b = world.origin[1] + (iy - pad) * world.resolution
    qx = np.clip(x, a, a + world.resolution)
    qy = np.clip(y, b, b + world.resolution)
    d = np.hypot(qx - x, qy - y)
    k = int(np.argmin(d))
    return float(d[k]), float(qx[k]), float(qy[k])


def world_from(grid: npt.NDArray[np.bool_]) -> WorldMap:
    return WorldMap(occupied=grid, resolution=RES, origin=ORIGIN)


grids = st.tuples(st.integers(3, 14), st.integers(3, 14), st.integers(0, 2**32 - 1),
                  st.floats(0.05, 0.5)).map(
    lambda t: np.random.default_rng(t[2]).random((t[0], t[1])) < t[3])


@st.composite
def scene(draw: st.DrawFn) -> tuple[WorldMap, float, float]:
    grid = draw(grids)
    world = world_from(grid)
    fx = draw(st.floats(0.0, 1.0, exclude_max=True))
    fy = draw(st.floats(0.0, 1.0, exclude_max=True))
    return world, ORIGIN[0] + fx * world.width_m, ORIGIN[1] + fy * world.height_m


@settings(max_examples=150, deadline=None)
@given(scene())
def test_distance_and_direction_match_brute_force(case: tuple[WorldMap, float, float]) -> None:
    world, x, y = case
    clearance = Clearance(world)
    d_brute = brute_nearest(world, x, y)[0]
    assert math.isclose(clearance.distance(x, y), d_brute, abs_tol=1e-12)
    if d_brute > 1e-9:
        dx, dy = clearance.contact_direction(x, y)
        assert math.isclose(math.hypot(dx, dy), 1.0, abs_tol=1e-12)
        # The point one clearance along the direction lies on an obstacle.
        hit = brute_nearest(world, x + dx * d_brute, y + dy * d_brute)[0]
        assert hit < 1e-9


def brute_travel(world: WorldMap, x: float, y: float, heading: float, length: float,
                 radius: float, steps: int = 4000) -> float:
    """The last sampled position of the centre before the disc would overlap a square."""
    pad = 3
    occ = np.pad(world.occupied, pad, constant_values=True)
    iy, ix = np.nonzero(occ)
    a = world.origin[0] + (ix - pad) * world.resolution
    b = world.origin[1] + (iy - pad) * world.resolution
    s = np.linspace(0.0, length, steps + 1)[:, None]
    px, py = x + s * math.cos(heading), y + s * math.sin(heading)
    dx = np.maximum(np.maximum(a - px, px - a - world.resolution), 0.0)
    dy = np.maximum(np.maximum(b - py, py - b - world.resolution), 0.0)
    overlap = np.nonzero(np.hypot(dx, dy).min(axis=1) < radius - 1e-9)[0]
    if overlap.size == 0:
        return length
    return float(s[max(int(overlap[0]) - 1, 0), 0])


@settings(max_examples=120, deadline=None)
@given(scene(), st.floats(0.0, 2 * math.pi), st.floats(0.0, 0.6), st.floats(0.005, 0.2))
def test_free_travel_matches_brute_force(case: tuple[WorldMap, float, float], heading: float,
                                         length: float, radius: float) -> None:
    world, x, y = case
    clearance = Clearance(world)
    start_clear = brute_nearest(world, x, y)[0]
    travel = clearance.free_travel(x, y, heading, length, radius)
    assert 0.0 <= travel <= length
    if start_clear < radius - 1e-9 or length == 0.0:
        return  # already overlapping: covered by the contact tests below
    step = length / 4000
    expected = brute_travel(world, x, y, heading, length, radius)
    assert expected - 1e-9 <= travel <= expected + step + 1e-9
    # At the stop the disc overlaps nothing and, unless it went the whole way, touches.
    ex, ey = x + travel * math.cos(heading), y + travel * math.sin(heading)
    end_clear = brute_nearest(world, ex, ey)[0]
    assert end_clear >= radius - 1e-6
    if travel < length:
        assert end_clear <= radius + 1e-6


def box_world(n: int = 40) -> WorldMap:
    grid = np.zeros((n, n), dtype=bool)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = True
    grid[15:25, 15:25] = True
    return WorldMap(occupied=grid, resolution=RES, origin=(0.0, 0.0))


def test_stops_exactly_at_contact_then_refuses_to_go_further() -> None:
    world, r = box_world(), 0.17
    clearance = Clearance(world)
    travel = clearance.free_travel(1.0, 0.5, -math.pi / 2, 5.0, r)
    # Bottom wall row 0 ends at y = RES; the centre stops r above it.
    assert math.isclose(0.5 - travel, RES + r, abs_tol=1e-9)
    y = 0.5 - travel
    assert clearance.free_travel(1.0, y, -math.pi / 2, 1.0, r) == 0.0
    assert clearance.free_travel(1.0, y, -math.pi / 2 + 0.3, 1.0, r) == 0.0
    assert clearance.free_travel(1.0, y, math.pi / 2, 0.2, r) == 0.2
    assert clearance.free_travel(1.0, y, 0.0, 0.05, r) == 0.05  # sliding along the wall
    assert clearance.free_travel(1.0, y, math.pi, 0.05, r) == 0.05
    assert clearance.is_valid(1.0, y, r)
    assert not clearance.is_valid(1.0, y - 1e-6, r)


def test_sliding_along_a_wall_reaches_the_corner() -> None:
    world, r = box_world(), 0.17
    clearance = Clearance(world)
    y = RES + r
    travel = clearance.free_travel(0.4, y, 0.0, 10.0, r)
    # Right wall column 39 starts at x = 39 * RES; the disc's east point stops there.
    assert math.isclose(0.4 + travel, 39 * RES - r, abs_tol=1e-9)


def test_corner_contact_is_on_the_corner_circle() -> None:
    world, r = box_world(), 0.1
    clearance = Clearance(world)
    # Aim diagonally at the block's lower-left corner (0.75, 0.75) from below-left, offset so
    # that the disc meets the corner itself rather than a face.
    heading = math.radians(45.0)
    x0, y0 = 0.4 + 0.05, 0.4 - 0.05
    travel = clearance.free_travel(x0, y0, heading, 2.0, r)
    cx, cy = x0 + travel * math.cos(heading), y0 + travel * math.sin(heading)
    assert math.isclose(math.hypot(cx - 0.75, cy - 0.75), r, abs_tol=1e-9)
    dx, dy = clearance.contact_direction(cx, cy)
    assert math.isclose(dx, (0.75 - cx) / r, abs_tol=1e-6)
    assert math.isclose(dy, (0.75 - cy) / r, abs_tol=1e-6)


def test_outside_or_inside_obstacles_is_blocked() -> None:
    world = box_world()
    clearance = Clearance(world)
    assert clearance.distance(-1.0, 0.5) == 0.0
    assert clearance.distance(1.0, 1.0) == 0.0  # inside the block
    assert clearance.free_travel(1.0, 1.0, 0.0, 1.0, 0.0) == 0.0
    assert clearance.free_travel(-1.0, 0.5, 0.0, 1.0, 0.1) == 0.0
    assert not clearance.is_valid(1.0, 1.0, 0.01)
    assert clearance.contact_direction(1.0, 1.0) != (0.0, 0.0)


def test_long_moves_across_a_large_map_are_exact() -> None:
    grid = np.zeros((300, 300), dtype=bool)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = True
    grid[100:160, 140:150] = True
    res, r = 0.17 / 7, 0.17
    world = WorldMap(occupied=grid, resolution=res, origin=(0.0, 0.0))
    clearance = Clearance(world)
    # Along the bottom wall in contact, then across the map into the bar's face.
    y = res + r
    assert math.isclose(clearance.free_travel(0.3, y, 0.0, 20.0, r), 299 * res - r - 0.3,
                        abs_tol=1e-9)
    y_mid = 130 * res
    assert math.isclose(clearance.free_travel(0.3, y_mid, 0.0, 20.0, r),
                        140 * res - r - 0.3, abs_tol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_disc_moved_in_small_steps_never_overlaps(seed: int) -> None:
    """The simulator's use: many short moves, headings drifting, often sliding on contacts."""
    rng = np.random.default_rng(seed)
    grid = rng.random((16, 16)) < 0.08
    grid[6:10, 6:10] = False
    world, r = world_from(grid), 0.06
    clearance = Clearance(world)
    x, y = world.pixel_to_world(8, 8)
    if not clearance.is_valid(x, y, r):
        return
    heading = float(rng.uniform(0, 2 * math.pi))
    for _ in range(300):
        travel = clearance.free_travel(x, y, heading, 0.01, r)
        x, y = x + travel * math.cos(heading), y + travel * math.sin(heading)
        assert brute_nearest(world, x, y)[0] >= r - 1e-6
        if travel < 0.01:  # in contact: turn a little, sometimes into the obstacle
            heading += float(rng.uniform(-1.0, 1.0))
        else:
            heading += float(rng.normal(0.0, 0.05))


def numpy_contact_points(world: WorldMap, x: float, y: float, reach: float
                         ) -> list[tuple[float, float]]:
    """contact_points as numpy would work it out: the nearest point of every square an
    outside disc can touch first (occupied, a free 4-neighbour; the image padded with one
    occupied ring), in row-major order, kept when np.hypot says it is within reach."""
    iy, ix = np.nonzero(boundary_squares(np.pad(world.occupied, 1, constant_values=True)))
    a, b = (ix - 1).astype(np.float64), (iy - 1).astype(np.float64)
    u, v = (x - world.origin[0]) / world.resolution, (y - world.origin[1]) / world.resolution
    limit = reach / world.resolution
    qa, qb = np.clip(u, a, a + 1.0), np.clip(v, b, b + 1.0)
    near = np.hypot(qa - u, qb - v) <= limit
    return [(world.origin[0] + float(qu) * world.resolution,
             world.origin[1] + float(qv) * world.resolution)
            for qu, qv in zip(qa[near], qb[near], strict=True)]


@settings(max_examples=150, deadline=None)
@given(scene(), st.sampled_from([0.05, 0.17, 0.1705, 0.3]), st.booleans())
def test_contact_points_match_numpy(case: tuple[WorldMap, float, float], reach: float,
                                    on_grid: bool) -> None:
    world, x, y = case
    if on_grid:
        # Exactly reach from a square's side, along a pixel row: the tie at the limit.
        x = ORIGIN[0] + round((x - ORIGIN[0]) / RES) * RES + reach
    clearance = Clearance(world)
    for _ in range(2):  # the second answer comes from the pixel's cache
        assert clearance.contact_points(x, y, reach) == numpy_contact_points(world, x, y,
                                                                             reach)
