"""Drawing a run: size, the legend's colours, masks and legs where they belong."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from PIL import Image

from btheta_daemon.evaluation.draw import (
    COVERED,
    END_MARK,
    INACCESSIBLE,
    LEG_COLOURS,
    MISSED,
    OBSTACLE,
    START_MARK,
    CoverageMasks,
    draw_run,
    lane_anchors,
    legend_height,
)
from btheta_daemon.evaluation.trace import Kind, Trace
from btheta_daemon.sim.world import WorldMap


def small_world() -> WorldMap:
    occ = np.zeros((10, 20), dtype=bool)
    occ[4:6, 9:11] = True
    return WorldMap(occupied=occ, resolution=0.1, origin=(-1.0, 0.0))


def colours(image: Image.Image) -> set[tuple[int, int, int]]:
    return {tuple(c) for c in np.asarray(image).reshape(-1, 3).tolist()}


def sample_trace() -> Trace:
    return Trace(points=((-0.8, 0.2), (-0.8, 0.8), (-0.5, 0.8), (-0.5, 0.2), (0.5, 0.2),
                         (0.5, 0.8)),
                 kinds=("boustrophedon", "boundary", "boustrophedon", "backtracking",
                        "boustrophedon"))


def test_picture_has_the_map_scaled_plus_a_legend_and_every_colour() -> None:
    world = small_world()
    covered = np.zeros((40, 80), dtype=bool)
    covered[:, :40] = True
    accessible = np.ones((40, 80), dtype=bool)
    accessible[:, 76:] = False
    image = draw_run(world, sample_trace(), CoverageMasks(covered, accessible), scale=30)
    assert image.size == (600, 300 + legend_height(600))
    present = colours(image)
    for colour in (COVERED, MISSED, OBSTACLE, INACCESSIBLE, START_MARK, END_MARK,
                   *LEG_COLOURS.values()):
        assert colour in present, colour
    pixels = np.asarray(image)
    # Map pixel (9, 4) is an obstacle; image row 0 is the top (north), so it shows at
    # rows 120..179 from the top (iy 5 and 4 of 10), columns 270..329.
    assert tuple(pixels[150, 280]) == OBSTACLE and tuple(pixels[190, 280]) != OBSTACLE
    # The east part was not covered but is accessible: red; the last columns are not.
    assert tuple(pixels[50, 500]) == MISSED and tuple(pixels[50, 595]) == INACCESSIBLE


def test_without_masks_the_map_is_plain_and_legs_are_still_drawn() -> None:
    image = draw_run(small_world(), sample_trace(), scale=10, title="plain")
    assert image.size == (200, 100 + legend_height(200))
    assert MISSED not in colours(image.crop((0, 0, 200, 100)))
    assert LEG_COLOURS["boustrophedon"] in colours(image.crop((0, 0, 200, 100)))


def test_masks_of_the_wrong_size_are_refused() -> None:
    masks = CoverageMasks(np.zeros((7, 9), dtype=bool), np.zeros((7, 9), dtype=bool))
    with pytest.raises(ValueError, match="whole multiple"):
        draw_run(small_world(), sample_trace(), masks)


def test_backtracking_is_dashed_even_along_many_short_legs() -> None:
    # The true path comes in legs of a few millimetres: the dashes must run on across them.
    xs = [-0.9 + 0.002 * i for i in range(800)]
    points = tuple((x, 0.5) for x in xs)
    back: Kind = "backtracking"
    kinds = (back,) * (len(points) - 1)
    trace = Trace(points=points, kinds=kinds)
    image = draw_run(small_world(), trace, scale=20)
    row = np.asarray(image)[100, 40:320]  # y = 0.5 m: image row 100 at 20 px per 0.1 m
    drawn = [tuple(c) == LEG_COLOURS["backtracking"] for c in row.tolist()]
    assert 0.4 < sum(drawn) / len(drawn) < 0.8  # dashes and gaps, about 9 on, 6 off
    switches = sum(1 for a, b in itertools.pairwise(drawn) if a != b)
    assert switches >= 2 * len(drawn) // 20


def test_each_region_is_numbered_halfway_along_its_longest_lane() -> None:
    trace = sample_trace()
    regions = trace.regions()
    assert len(regions) == 2
    first = lane_anchors(trace, *regions[0])
    # Region 1's longest lane is (-0.8, 0.2) -> (-0.8, 0.8) (0.6 m; the other is 0.6 m too
    # but comes later): its middle is (-0.8, 0.5).
    assert first[0] == pytest.approx((-0.8, 0.5))
    assert lane_anchors(trace, *regions[1])[0] == pytest.approx((0.5, 0.5))
    image = np.asarray(draw_run(small_world(), trace, scale=30))
    # A white box over the lane holds the number: the lane colour is gone at its centre
    # and the box outline (the lane colour) lies around it.
    x, y = round((-0.8 + 1.0) / 0.1 * 30), round((1.0 - 0.5) / 0.1 * 30)
    box = image[y - 14:y + 15, x - 12:x + 13].reshape(-1, 3).tolist()
    assert tuple(image[y, x]) != LEG_COLOURS["boustrophedon"]
    assert sum(tuple(c) == (255, 255, 255) for c in box) > 100
    assert LEG_COLOURS["boustrophedon"] in {tuple(c) for c in box}


def test_labels_of_coincident_marks_do_not_overlap() -> None:
    # E1 and S2 at one spot (a region ending where the next begins, no backtracking
    # between): each label gets its own place.
    trace = sample_trace()
    image = draw_run(small_world(), trace, scale=30,
                     starts=[(-0.8, 0.2), (0.0, 0.5)], ends=[(0.0, 0.5), (0.5, 0.8)])
    pixels = np.asarray(image)
    assert END_MARK in colours(image) and START_MARK in colours(image)
    x, y = round((0.0 + 1.0) / 0.1 * 30), round((1.0 - 0.5) / 0.1 * 30)
    near = pixels[y - 60:y + 60, x - 10:x + 90].reshape(-1, 3).tolist()
    assert sum(tuple(c) == START_MARK for c in near) > 30  # S2's text, not hidden by E1's
    assert sum(tuple(c) == END_MARK for c in near) > 30
