"""Which way round to follow a boundary (section 3.2.1): LDBM or RDBM, chosen from memory."""

from __future__ import annotations

import math
import random
from typing import Literal

from btheta_daemon.coverage.model_m import Cell, ModelM

BoundaryMode = Literal["ldbm", "rdbm"]


def side_cell(cell: Cell, heading: float, left: bool) -> Cell:
    """The neighbour of cell on the robot's left (or right) side, rounded to 8 directions."""
    angle = heading + (math.pi / 2 if left else -math.pi / 2)
    k = round(angle / (math.pi / 4))
    a = k * math.pi / 4
    return (cell[0] + round(math.cos(a)), cell[1] + round(math.sin(a)))


def choose_mode(model: ModelM, cell: Cell, heading: float, rng: random.Random) -> BoundaryMode:
    """Section 3.2.1: left covered and right not -> RDBM; the reverse -> LDBM; else random."""
    left = model.is_covered(side_cell(cell, heading, left=True))
    right = model.is_covered(side_cell(cell, heading, left=False))
    if left and not right:
        return "rdbm"
    if right and not left:
        return "ldbm"
    return "ldbm" if rng.random() < 0.5 else "rdbm"
