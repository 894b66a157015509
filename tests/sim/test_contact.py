"""Bumper switches of a disc touching several obstacles at once (sim/contact.py)."""

from __future__ import annotations

import math

import numpy as np

from btheta_daemon.sim.contact import Nearest, bump_bits
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.world import WorldMap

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
