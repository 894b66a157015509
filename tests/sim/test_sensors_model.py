"""The IR caster's shortcuts (free bounding box, clearance bound) never change a reading."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.sensors_model import IR_RANGE, LIGHT_BUMP_ANGLES, IrCaster
from btheta_daemon.sim.world import WorldMap


def _world(seed: int) -> WorldMap:
    rng = np.random.default_rng(seed)
    occ = rng.random((24, 30)) < 0.08
    occ[10:13, 5:20] = True
    return WorldMap(occupied=occ, resolution=0.025, name=f"speckle-{seed}")


class _Walker(IrCaster):
    """The caster with its shortcuts off: every ray is walked cell by cell."""

    def _box_free(self, ix: int, iy: int, eu: float, ev: float, east: bool,
                  north: bool) -> bool:
        return False


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 5), st.floats(-0.1, 0.85), st.floats(-0.1, 0.7),
       st.floats(-math.pi, math.pi), st.sampled_from([IR_RANGE, 0.05, 0.4]))
def test_rays_match_the_plain_cell_walk(seed: int, x: float, y: float, angle: float,
                                        reach: float) -> None:
    world = _world(seed)
    fast = IrCaster(world, Clearance(world).lower_grid)
    plain = _Walker(world)
    # Axis-aligned and diagonal headings are the walk's tie cases.
    for heading in (angle, 0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4):
        dx, dy = math.cos(heading), math.sin(heading)
        assert fast.ray(x, y, dx, dy, reach) == plain.ray(x, y, dx, dy, reach)


def test_a_wall_ahead_is_seen_and_an_empty_room_is_not() -> None:
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 30] = True
    caster = IrCaster(WorldMap(occupied=occ, resolution=0.025, name="wall"))
    assert math.isclose(caster.ray(0.5, 0.5, 1.0, 0.0, IR_RANGE), 0.25, abs_tol=1e-12)
    assert caster.ray(0.5, 0.5, -1.0, 0.0, IR_RANGE) == math.inf
    assert caster.ray(0.5, 0.5, 0.0, 1.0, IR_RANGE) == math.inf


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 5), st.lists(st.tuples(st.floats(0.0, 0.75), st.floats(0.0, 0.6),
                                             st.sampled_from([0.0, 1.0, -2.5, 3.0])),
                                   min_size=1, max_size=6))
def test_all_sensors_read_what_each_reads_alone(seed: int,
                                                poses: list[tuple[float, float, float]]
                                                ) -> None:
    world = _world(seed)
    caster = IrCaster(world, Clearance(world).lower_grid)
    # Headings repeat on purpose: directions are kept while the heading stays the same.
    for x, y, theta in poses:
        alone = tuple(caster.read(x, y, theta, angle, 0.05) for angle in LIGHT_BUMP_ANGLES)
        assert caster.read_all(x, y, theta, LIGHT_BUMP_ANGLES, 0.05, 0.0) == alone
