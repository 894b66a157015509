"""The robot's own record of swept floor (SweptMap)."""

from __future__ import annotations

from btheta_daemon.coverage.swept import SweptMap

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
