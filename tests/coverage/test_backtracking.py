"""Backtracking points (eqs. 5-8, Fig. 5), the start directions and turns (eqs. 12-14)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.backtracking import (
    SIGMA_TERMS,
    backtracking_list,
    is_backtracking_point,
    segment_heading,
    sigma,
    start_directions,
    start_turn,
    turn_angle,
)
from btheta_daemon.coverage.model_m import DIRECTION_NAMES, ModelM, step

CELL = (0, 0)


def _model(uncovered: set[str], obstacle: set[str] | None = None) -> ModelM:
    """Cell (0, 0) covered; its neighbours covered except the uncovered ones (left unknown)
    and the obstacle ones (known blocked)."""
    m = ModelM(1.0)
    m.add(CELL)
    for name in DIRECTION_NAMES:
        nb = step(CELL, name)
        if obstacle and name in obstacle:
            m.mark_blocked(nb)
        elif name not in uncovered:
            m.add(nb)
    return m


@pytest.mark.parametrize(("side", "corner"), SIGMA_TERMS)
@pytest.mark.parametrize("corner_kind", ["covered", "obstacle"])
def test_each_fig5_pattern_alone_makes_a_backtracking_point(side: str, corner: str,
                                                            corner_kind: str) -> None:
    # Only s_i uncovered plus the other corner next to it, so that exactly this term fires.
    other_corners = {c for s, c in SIGMA_TERMS if s == side and c != corner}
    obstacle = {corner} if corner_kind == "obstacle" else set()
    m = _model(uncovered={side, *other_corners}, obstacle=obstacle)
    assert sigma(m, CELL) == 1
    assert is_backtracking_point(m, CELL)


@pytest.mark.parametrize(("side", "corner"), SIGMA_TERMS)
def test_pattern_needs_its_blocked_corner(side: str, corner: str) -> None:
    # The same side cell uncovered but both corners beside it uncovered too: no corner of a
    # region, no backtracking point (the edge of a region is not a starting point).
    corners = {c for s, c in SIGMA_TERMS if s == side}
    m = _model(uncovered={side, *corners})
    assert sigma(m, CELL) == 0
    assert not is_backtracking_point(m, CELL)
    del corner


def test_interior_and_isolated_cells_are_not_backtracking_points() -> None:
    assert sigma(_model(uncovered=set()), CELL) == 0
    assert sigma(_model(uncovered=set(DIRECTION_NAMES)), CELL) == 0


def test_sigma_counts_every_term() -> None:
    # E and W uncovered, all four corners blocked: b(E,NE) b(E,SE) b(W,NW) b(W,SW).
    m = _model(uncovered={"E", "W"})
    assert sigma(m, CELL) == 4


def test_backtracking_list_is_eq8_over_m() -> None:
    m = ModelM(1.0)
    for i in range(3):
        m.add((i, 0))
    m.mark_blocked((0, 1))
    m.mark_blocked((1, 1))
    # Row above: (2, 1) uncovered with blocked NW corner (1, 1) for cell (2, 0).
    listed = backtracking_list(m)
    assert (2, 0) in listed
    assert all(m.is_covered(c) for c in listed)
    assert set(listed) == {c for c in m.covered if sigma(m, c) >= 1}


def test_start_direction_north_first_then_priority_list() -> None:
    m = ModelM(1.0)
    m.add(CELL)
    assert start_directions(m, CELL)[0] == "N"
    m.mark_blocked(step(CELL, "N"))
    assert start_directions(m, CELL)[:6] == ["NE", "E", "SE", "NW", "W", "SW"]
    m.mark_blocked(step(CELL, "NE"))
    m.add(step(CELL, "E"))
    assert start_directions(m, CELL)[0] == "SE"


def test_start_direction_south_list() -> None:
    m = ModelM(1.0)
    m.add(CELL)
    m.mark_blocked(step(CELL, "S"))
    assert start_directions(m, CELL, prefer_north=False)[:6] == \
        ["SE", "E", "NE", "SW", "W", "NW"]


@pytest.mark.parametrize(("name", "gamma"), [
    ("SW", -3 * math.pi / 4), ("S", -math.pi / 2), ("SE", -math.pi / 4), ("E", 0.0),
    ("NE", math.pi / 4), ("N", math.pi / 2), ("NW", 3 * math.pi / 4), ("W", math.pi),
])
def test_eq14_turn_is_gamma_minus_heading(name: str, gamma: float) -> None:
    m = ModelM(1.0)
    m.add(CELL)
    for other in DIRECTION_NAMES:
        if other != name:
            m.mark_blocked(step(CELL, other))
    heading = 0.3
    result = start_turn(m, CELL, heading)
    assert result is not None
    assert result[0] == name
    assert result[1] == pytest.approx(turn_angle(gamma, heading))
    assert -math.pi < result[1] <= math.pi


def test_eq12_heading_range_and_eq13_turn() -> None:
    assert segment_heading((0.0, 0.0), (-1.0, 0.0)) == pytest.approx(math.pi)
    assert segment_heading((0.0, 0.0), (0.0, -2.0)) == pytest.approx(-math.pi / 2)
    assert turn_angle(-3.0, 3.0) == pytest.approx(-6.0 + 2 * math.pi)
    assert turn_angle(math.pi, 0.0) == pytest.approx(math.pi)


def test_no_start_direction_when_surrounded() -> None:
    m = _model(uncovered=set())
    assert start_turn(m, CELL, 0.0) is None


@settings(max_examples=60, deadline=None)
@given(st.sets(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=40),
       st.sets(st.tuples(st.integers(-1, 7), st.integers(-1, 7)), max_size=20),
       st.sets(st.tuples(st.integers(-1, 7), st.integers(-1, 7)), max_size=20))
def test_list_matches_eq_7_while_cells_settle(covered: set[tuple[int, int]],
                                              blocked: set[tuple[int, int]],
                                              later: set[tuple[int, int]]) -> None:
    """L stays exactly the cells with Sigma >= 1 when it is asked again after more cells
    were covered or blocked (settled cells are skipped, never wrongly)."""
    m = ModelM(0.34)
    for cell in sorted(covered):
        m.add(cell)
    for cell in sorted(blocked):
        m.mark_blocked(cell)
    assert backtracking_list(m) == [c for c in m.order if sigma(m, c) >= 1]
    for cell in sorted(later):
        m.add(cell)
    assert backtracking_list(m) == [c for c in m.order if sigma(m, c) >= 1]


@settings(max_examples=60, deadline=None)
@given(st.sets(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=40),
       st.sets(st.tuples(st.integers(-1, 7), st.integers(-1, 7)), max_size=20),
       st.sets(st.tuples(st.integers(-1, 7), st.integers(-1, 7)), max_size=10))
def test_the_list_is_the_same_on_a_grid_with_a_prior_that_claims_nothing(
        covered: set[tuple[int, int]], blocked: set[tuple[int, int]],
        later: set[tuple[int, int]]) -> None:
    """Without a prior the list is read off the sets directly; a prior answering False
    everywhere leaves the same M, and the list (and the settled cells) must agree."""
    plain, asked = ModelM(0.34), ModelM(0.34, prior=lambda centre, half: False)
    assert not plain.has_prior and asked.has_prior
    for m in plain, asked:
        for cell in sorted(covered):
            m.add(cell)
        for cell in sorted(blocked):
            m.mark_blocked(cell)
    assert backtracking_list(plain) == backtracking_list(asked)
    assert plain.settled == asked.settled
    for m in plain, asked:
        for cell in sorted(later):
            m.add(cell)
    assert backtracking_list(plain) == backtracking_list(asked)
    assert plain.settled == asked.settled
