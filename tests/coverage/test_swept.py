"""The robot's own record of swept floor (SweptMap)."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.swept import RIM_MARGIN, SweptMap

D = 0.34


def test_a_cell_against_the_wall_is_not_taken_for_a_valid_centre() -> None:
    """A boundary sweep with its centre r off a wall at y = 0 sweeps y in (0, d). A cell
    centred 1 cm too close to the wall has its whole square swept as far as raster centres
    tell, but the disc there would reach into the wall."""
    swept = SweptMap(D)
    swept.sweep(0.0, D / 2, 3.0, D / 2)
    near = D / 2 - 0.01
    assert swept.square_swept(1.5, near, D / 2)
    assert not swept.disc_swept(1.5, near, D / 2)
    swept.sweep(0.0, D, 3.0, D)
    swept.sweep(0.0, 1.5 * D, 3.0, 1.5 * D)
    assert swept.disc_swept(1.5, D, D / 2)


def test_disc_swept_needs_every_cell_of_the_disc() -> None:
    swept = SweptMap(D)
    swept.sweep(0.0, 0.0, 1.0, 0.0)
    swept.sweep(0.0, 0.5, 1.0, 0.5)
    # Between the two lanes a strip is left: a disc there is not swept, one on a lane end
    # at the edge of the raster neither.
    assert not swept.disc_swept(0.5, 0.25, D / 2)
    swept.sweep(0.0, 0.25, 1.0, 0.25)
    assert swept.disc_swept(0.5, 0.25, D / 2)
    assert not swept.disc_swept(100.0, 0.0, D / 2)


def _one_capsule(swept: SweptMap, x0: float, y0: float, x1: float, y1: float
                 ) -> npt.NDArray[np.bool_]:
    """The capsule test one segment at a time over the whole raster, written plainly."""
    rows, cols = swept.grid.shape
    px = (swept.x0 + (np.arange(cols) + 0.5) * swept.cell - x0)[None, :]
    py = (swept.y0 + (np.arange(rows) + 0.5) * swept.cell - y0)[:, None]
    ax, ay = x1 - x0, y1 - y0
    length2 = ax * ax + ay * ay
    scale = 1.0 / length2 if length2 > 0.0 else 0.0
    u = np.clip((px * ax + py * ay) * scale, 0.0, 1.0)
    dx, dy = px - u * ax, py - u * ay
    limit = swept.radius - RIM_MARGIN
    inside: npt.NDArray[np.bool_] = dx * dx + dy * dy <= limit * limit
    return inside



_coord = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
# Ends on cell centres and edges, where rounding ties are likeliest.
_snapped = st.integers(min_value=-120, max_value=120).map(lambda k: k * D / 20)
_move = st.tuples(st.one_of(_coord, _snapped), st.one_of(_coord, _snapped),
                  st.sampled_from(["free", "same x", "same y", "still"]), st.booleans())


@settings(max_examples=40, deadline=None)
@given(st.lists(_move, min_size=1, max_size=30))
def test_deferred_sweeps_mark_exactly_what_the_plain_capsule_test_does(
        moves: list[tuple[float, float, str, bool]]) -> None:
    """Sweeps are marked in batches when the raster is next read; whenever it is read, it
    holds exactly the cells the plain capsule test of some sweep so far holds (all inside
    the first raster here, which never grows)."""
    swept = SweptMap(D)
    expected = np.zeros_like(swept.grid)
    x, y = 0.0, 0.0
    for nx, ny, kind, read in moves:
        nx, ny = {"free": (nx, ny), "same x": (x, ny), "same y": (nx, y),
                  "still": (x, y)}[kind]
        swept.sweep(x, y, nx, ny)
        expected |= _one_capsule(swept, x, y, nx, ny)
        if read:
            assert (swept.grid == expected).all()
        x, y = nx, ny
    assert swept.grid.shape == expected.shape
    assert (swept.grid == expected).all()


def test_sweeps_pending_when_the_raster_grows_are_marked_on_the_raster_they_were_made_on(
        ) -> None:
    deferred, at_once = SweptMap(D), SweptMap(D)
    path = [(0.0, 0.0), (0.37, 0.11), (0.37, 1.3), (-0.2, 1.3), (9.0, -7.5), (9.1, -7.4)]
    for (x0, y0), (x1, y1) in pairwise(path):
        deferred.sweep(x0, y0, x1, y1)
        at_once.sweep(x0, y0, x1, y1)
        assert at_once.grid.shape
    assert deferred.grid.shape == at_once.grid.shape == (640, 640)
    assert (deferred.grid == at_once.grid).all()
    assert deferred.is_swept(9.05, -7.45) and deferred.is_swept(0.2, 0.05)


_query = st.tuples(st.one_of(_coord, _snapped), st.one_of(_coord, _snapped),
                   st.sampled_from(["point", "square", "disc"]))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(_move, _query), min_size=1, max_size=30))
def test_queries_between_sweeps_answer_as_if_every_sweep_were_marked_at_once(
        steps: list[tuple[tuple[float, float, str, bool], tuple[float, float, str]]]) -> None:
    """is_swept, square_swept and disc_swept answer from the marked cells where pending
    sweeps cannot change the answer; the answers are those of a raster read (so marked)
    after every sweep."""
    deferred, marked = SweptMap(D), SweptMap(D)
    x, y = 0.0, 0.0
    for (nx, ny, kind, _), (qx, qy, query) in steps:
        nx, ny = {"free": (nx, ny), "same x": (x, ny), "same y": (nx, y),
                  "still": (x, y)}[kind]
        deferred.sweep(x, y, nx, ny)
        marked.sweep(x, y, nx, ny)
        assert marked.grid.shape
        for q in (nx, ny), (qx, qy):
            if query == "point":
                assert deferred.is_swept(*q) == marked.is_swept(*q)
            elif query == "square":
                assert deferred.square_swept(*q, D / 2) == marked.square_swept(*q, D / 2)
            else:
                assert deferred.disc_swept(*q, D / 4) == marked.disc_swept(*q, D / 4)
        x, y = nx, ny
    assert (deferred.grid == marked.grid).all()


def _lanes_leave_a_strip(swept: SweptMap, x: float, y: float) -> bool:
    """Whether two touching lanes d apart, the first along x, leave raster between them
    unswept (checked over the lanes' middle stretch)."""
    swept.sweep(x, y - 1.0, x, y + 1.0)
    swept.sweep(x + D, y - 1.0, x + D, y + 1.0)
    return not swept.square_swept(x + D / 2, y, D / 2)


@settings(max_examples=60, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_lanes_of_a_grid_centred_on_a_raster_corner_leave_no_strip(x: float, y: float) -> None:
    swept = SweptMap(D)
    cx, cy = swept.corner_near(x, y)
    assert np.hypot(cx - x, cy - y) <= swept.cell / np.sqrt(2) + 1e-12
    assert not _lanes_leave_a_strip(swept, cx, cy)


def test_lanes_of_a_grid_centred_on_a_raster_centre_leave_a_strip() -> None:
    """Why the gap sweep lays its grids on raster corners: on a raster centre (where a
    drive onto a patch's point ends) the shared rim runs along a row of centres."""
    swept = SweptMap(D)
    cx, cy = swept.centre(300, 300)
    assert _lanes_leave_a_strip(swept, cx, cy)
