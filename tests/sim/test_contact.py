"""Bumper switches of a disc touching several obstacles at once, and sliding along a wall
except when pressed between two (sim/contact.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from btheta_daemon.sim.contact import Nearest, bump_bits, jammed, move_disc
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.world import WorldMap, load_map

RES = 0.01
RADIUS = 0.17


def _corner() -> Clearance:
    """A free floor with a wall along the bottom (y < 0.5) and one along the left (x < 0.5)."""
    grid = np.zeros((200, 200), dtype=bool)
    grid[:50, :] = True
    grid[:, :50] = True
    return Clearance(WorldMap(occupied=grid, resolution=RES, origin=(0.0, 0.0)))


def test_a_wall_ahead_presses_the_bumper_when_a_nearer_one_lies_beside() -> None:
    clearance = _corner()
    # Touching the bottom wall exactly, the left one 0.1 mm further: the nearest contact
    # is straight below while the robot faces west into the left wall.
    x, y = 0.5 + RADIUS + 0.0001, 0.5 + RADIUS
    assert bump_bits(Nearest(clearance), x, y, math.pi, RADIUS) == (True, True)


def test_a_wall_only_beside_presses_nothing() -> None:
    clearance = _corner()
    x, y = 1.0, 0.5 + RADIUS  # touching the bottom wall only, facing along it
    assert bump_bits(Nearest(clearance), x, y, math.pi, RADIUS) == (False, False)
    assert bump_bits(Nearest(clearance), x, y, -math.pi / 2, RADIUS) == (True, True)
    assert bump_bits(Nearest(clearance), x, y, -math.pi / 2 - 1.0, RADIUS) == (True, False)


def test_contact_points_lists_every_touching_wall() -> None:
    points = _corner().contact_points(0.5 + RADIUS, 0.5 + RADIUS, RADIUS + 1e-4)
    assert any(abs(px - 0.5) < 1e-9 for px, _ in points)
    assert any(abs(py - 0.5) < 1e-9 for _, py in points)


def _passage(width_px: int) -> Clearance:
    """Walls left of x = 0.5 and right of x = 0.5 + width (a vertical passage), open above."""
    grid = np.zeros((200, 200), dtype=bool)
    grid[:, :50] = True
    grid[:, 50 + width_px:] = True
    return Clearance(WorldMap(occupied=grid, resolution=RES, origin=(0.0, 0.0)))


@pytest.mark.parametrize(("width_px", "slides"), [(34, False), (36, True)])
def test_a_disc_slides_along_a_wall_unless_the_passage_is_its_own_width(
        width_px: int, slides: bool) -> None:
    clearance = _passage(width_px)
    x, y = 0.5 + RADIUS, 1.0  # touching the left wall
    # Heading a little left of straight up: the move is cut at once by the left wall.
    heading = math.pi / 2 + math.radians(3.0)
    nx, ny = x + 0.05 * math.cos(heading), y + 0.05 * math.sin(heading)
    move = move_disc(Nearest(clearance), x, y, nx, ny, RADIUS, 0.0)
    assert move.blocked
    assert (move.y - y > 0.04) is slides
    if not slides:
        assert (move.x, move.y) == pytest.approx((x, y), abs=1e-6)


def test_a_disc_in_a_concave_corner_slides_off_the_edge_it_drives_into() -> None:
    # paper-300-08 under the sloping edge of the L: two squares touch the disc at exactly
    # its radius, one straight above (the nearest) and one up to the left. Driven west-
    # south-west the move leaves the first and pushes into the second; sliding off the
    # first moved nothing, and the robot stood there with its wheels turning.
    path = Path(__file__).resolve().parents[2] / "maps" / "paper-300-08.yaml"
    clearance = Clearance(load_map(path))
    x, y = 2.6375633881184117, 0.34
    assert clearance.nearest_point(x, y)[0] == pytest.approx(RADIUS)
    heading = math.radians(-153.0)
    move = move_disc(Nearest(clearance), x, y, x + 0.003 * math.cos(heading),
                     y + 0.003 * math.sin(heading), RADIUS, 0.0)
    assert math.dist((move.x, move.y), (x, y)) > 0.002
    assert clearance.nearest_point(move.x, move.y)[0] >= RADIUS - 1e-9



@pytest.mark.parametrize("heading_deg", [90.0, 91.0, 93.0])
def test_a_passage_its_own_width_is_closed_at_its_mouth(heading_deg: float) -> None:
    # paper-400-02: north along the west wall the ellipse's edge comes within 0.34 m of it
    # (y 1.50 to 1.83). A drive exactly along the wall was never cut, so the disc got into
    # that stretch and then no move a hair off its axis got it out; it now stops short.
    path = Path(__file__).resolve().parents[2] / "maps" / "paper-400-02.yaml"
    clearance = Clearance(load_map(path))
    nearest = Nearest(clearance)
    x, y = 0.19428571428571428, 1.30
    heading = math.radians(heading_deg)
    for _ in range(200):
        move = move_disc(nearest, x, y, x + 0.003 * math.cos(heading),
                         y + 0.003 * math.sin(heading), RADIUS, 0.0)
        if (move.x, move.y) == (x, y):
            break
        x, y = move.x, move.y
    else:
        raise AssertionError("the disc was never stopped")
    assert 1.45 < y < 1.5
    assert not jammed(nearest, x, y, RADIUS)
    assert clearance.nearest_point(x, y)[0] >= RADIUS - 1e-9
    # Back the way it came is free.
    back = move_disc(nearest, x, y, x, y - 0.003, RADIUS, 0.0)
    assert back.y < y - 0.0029
