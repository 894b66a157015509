"""Draw a coverage run like the paper's figures 8 and 12 (Pillow).

The map with obstacles in black, the covered accessible area tinted, the accessible area the
run missed in red, the boustrophedon legs, boundary-following legs and (dashed) backtracking
legs in three colours, each boustrophedon region numbered in order on its lanes, its start
S_i and end E_i marked and labelled (labels placed so they do not hide each other), a
title, and a legend strip under the map. North is up.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw, ImageFont

from btheta_daemon.coverage.bcd_grid import BoolGrid
from btheta_daemon.evaluation.trace import Kind, Point, Trace
from btheta_daemon.sim.world import WorldMap

RGB = tuple[int, int, int]

FREE: RGB = (255, 255, 255)
INACCESSIBLE: RGB = (225, 225, 225)
OBSTACLE: RGB = (0, 0, 0)
COVERED: RGB = (196, 222, 255)
MISSED: RGB = (235, 30, 30)
LEG_COLOURS: dict[Kind, RGB] = {
    "boustrophedon": (20, 50, 190),
    "boundary": (0, 150, 60),
    "backtracking": (230, 120, 0),
}
START_MARK: RGB = (0, 150, 60)
END_MARK: RGB = (120, 0, 160)
TEXT: RGB = (0, 0, 0)

# About this many pixels along the map's longer side unless a scale is given.
TARGET_SIDE_PX = 1200
# With more regions than this the S_i / E_i labels would hide the map: dots only.
MAX_LABELLED_REGIONS = 40
LEGEND_ROW_PX = 28
# Backtracking dashes: this many pixels drawn, then this many left out, carried along the
# whole path (not restarted per leg: the true path's legs are only a few pixels long).
DASH_ON_PX = 9.0
DASH_OFF_PX = 6.0
TITLE_FONT_PX = 18


@dataclass(frozen=True, eq=False)
class CoverageMasks:
    """The judge's raster ([iy, ix], iy = 0 bottom, a whole multiple of the map's size)."""

    covered: BoolGrid
    accessible: BoolGrid


def auto_scale(world: WorldMap) -> int:
    """Image pixels per map pixel so that the longer side is about TARGET_SIDE_PX."""
    return max(1, round(TARGET_SIDE_PX / max(world.width_px, world.height_px)))


_LEGEND: tuple[tuple[str, RGB, str], ...] = (
    ("covered", COVERED, "box"), ("missed", MISSED, "box"),
    ("obstacle", OBSTACLE, "box"), ("not accessible", INACCESSIBLE, "box"),
    ("boustrophedon", LEG_COLOURS["boustrophedon"], "line"),
    ("region i (order)", LEG_COLOURS["boustrophedon"], "number"),
    ("boundary", LEG_COLOURS["boundary"], "line"),
    ("backtracking", LEG_COLOURS["backtracking"], "dash"),
    ("S_i start", START_MARK, "dot"), ("E_i end", END_MARK, "dot"),
)
_LEGEND_FONT_PX = 14


def _legend_layout(width: int) -> list[tuple[int, int, str, RGB, str]]:
    """(x, row, label, colour, style) of each legend entry, wrapped to the image width."""
    font = ImageFont.load_default(size=_LEGEND_FONT_PX)
    out = []
    x, row = 8, 0
    for label, colour, style in _LEGEND:
        entry = 24 + int(font.getlength(label)) + 18
        if x + entry > width and x > 8:
            x, row = 8, row + 1
        out.append((x, row, label, colour, style))
        x += entry
    return out


def legend_height(width: int) -> int:
    """Height of the legend strip under an image of that width."""
    return (_legend_layout(width)[-1][1] + 1) * LEGEND_ROW_PX + 8


def _background(world: WorldMap, masks: CoverageMasks | None, scale: int) -> Image.Image:
    occ = world.occupied
    if masks is None:
        rgb = np.full((*occ.shape, 3), FREE, dtype=np.uint8)
        rgb[occ] = OBSTACLE
    else:
        f = masks.covered.shape[0] // occ.shape[0]
        if masks.covered.shape != (occ.shape[0] * f, occ.shape[1] * f) or f < 1:
            raise ValueError(f"coverage masks {masks.covered.shape} are not a whole multiple "
                             f"of the map {occ.shape}")
        rgb = np.full((*masks.covered.shape, 3), INACCESSIBLE, dtype=np.uint8)
        rgb[masks.accessible & masks.covered] = COVERED
        rgb[masks.accessible & ~masks.covered] = MISSED
        fine_occ: npt.NDArray[np.bool_] = np.kron(occ, np.ones((f, f), dtype=bool))
        rgb[fine_occ] = OBSTACLE
    image = Image.fromarray(np.ascontiguousarray(rgb[::-1]), mode="RGB")
    size = (world.width_px * scale, world.height_px * scale)
    return image.resize(size, Image.Resampling.NEAREST)


Box = tuple[float, float, float, float]


def _overlaps(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


class _Canvas:
    def __init__(self, world: WorldMap, image: Image.Image, scale: int) -> None:
        self.world = world
        self.scale = scale
        self.draw = ImageDraw.Draw(image)
        self.width = max(2, round(scale * 0.6))
        self.font_px = max(12, min(18, 4 * scale + 6))
        self.font = ImageFont.load_default(size=self.font_px)
        self.taken: list[Box] = []  # label boxes placed so far

    def px(self, p: Point) -> tuple[float, float]:
        w = self.world
        return ((p[0] - w.origin[0]) / w.resolution * self.scale,
                (w.height_px - (p[1] - w.origin[1]) / w.resolution) * self.scale)

    def polyline(self, points: Sequence[Point], kind: Kind) -> None:
        pixels = [self.px(p) for p in points]
        colour = LEG_COLOURS[kind]
        if kind != "backtracking":
            self.draw.line(pixels, fill=colour, width=self.width, joint="curve")
            return
        for dash in _dashes(pixels):
            self.draw.line(dash, fill=colour, width=self.width)

    def mark(self, p: Point, colour: RGB) -> float:
        x, y = self.px(p)
        r = max(4.0, 1.2 * self.scale + 2)
        self.draw.ellipse([x - r, y - r, x + r, y + r], fill=colour, outline=FREE)
        self.taken.append((x - r + 1, y - r + 1, x + r - 1, y + r - 1))
        return r

    def label(self, p: Point, text: str, colour: RGB, r: float, below: bool) -> None:
        """Text beside the point, at the first nearby place no earlier label holds."""
        x, y = self.px(p)
        w = self.font.getlength(text)
        h = float(self.font_px)
        down, up = (y + r, y - r - h), (y - r - h, y + r)
        spots = [(x + r, v) for v in (down if below else up)]
        spots += [(x - r - w, v) for v in (down if below else up)]
        spots += [(x + r, y + k * h) for k in (1.5, -2.5, 2.5, -3.5)]
        for sx, sy in spots:
            box = (sx - 1, sy - 1, sx + w + 1, sy + h + 1)
            if not any(_overlaps(box, t) for t in self.taken):
                break
        else:
            sx, sy = spots[0]
            box = (sx - 1, sy - 1, sx + w + 1, sy + h + 1)
        self.taken.append(box)
        self.draw.text((sx, sy), text, fill=colour, font=self.font, stroke_width=2,
                       stroke_fill=FREE)

    def number(self, places: Sequence[Point], text: str) -> None:
        """A region's number in a white box outlined in the boustrophedon colour, at the
        first of `places` where it hides no earlier label or number."""
        w, h = self.font.getlength(text) + 8, self.font_px + 6
        boxes = [(x - w / 2, y - h / 2, x + w / 2, y + h / 2)
                 for x, y in (self.px(p) for p in places)]
        box = next((b for b in boxes if not any(_overlaps(b, t) for t in self.taken)),
                   boxes[0])
        x, y = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
        self.taken.append(box)
        colour = LEG_COLOURS["boustrophedon"]
        self.draw.rounded_rectangle(box, radius=4, fill=FREE, outline=colour, width=2)
        self.draw.text((x, y), text, fill=colour, font=self.font, anchor="mm")


def _dashes(pixels: Sequence[tuple[float, float]]) -> list[list[tuple[float, float]]]:
    """The drawn pieces of a dashed polyline, the dash pattern running on across vertices."""
    out: list[list[tuple[float, float]]] = []
    period = DASH_ON_PX + DASH_OFF_PX
    phase = 0.0  # distance along the pattern at the current point
    current: list[tuple[float, float]] = []
    for a, b in itertools.pairwise(pixels):
        length = math.dist(a, b)
        done = 0.0
        while done < length:
            on = phase % period < DASH_ON_PX
            step = min(length - done, (DASH_ON_PX if on else period) - phase % period)
            t0, t1 = done / length, (done + step) / length
            if on:
                start = (a[0] + (b[0] - a[0]) * t0, a[1] + (b[1] - a[1]) * t0)
                end = (a[0] + (b[0] - a[0]) * t1, a[1] + (b[1] - a[1]) * t1)
                if not current:
                    current.append(start)
                current.append(end)
            elif current:
                out.append(current)
                current = []
            done += step
            phase += step
    if len(current) > 1:
        out.append(current)
    return out


def _stretches(trace: Trace) -> list[tuple[Kind, list[Point]]]:
    """Maximal runs of legs of one kind, as polylines."""
    out: list[tuple[Kind, list[Point]]] = []
    for i, kind in enumerate(trace.kinds):
        if out and out[-1][0] == kind:
            out[-1][1].append(trace.points[i + 1])
        else:
            out.append((kind, [trace.points[i], trace.points[i + 1]]))
    return out


# Where along a region's longest lane stretch its number may go, in order of preference.
_NUMBER_AT = (0.5, 0.3, 0.7, 0.15, 0.85, 0.05, 0.95)


def _along(points: Sequence[Point], fraction: float) -> Point:
    total = sum(math.dist(a, b) for a, b in itertools.pairwise(points))
    goal, walked = fraction * total, 0.0
    for a, b in itertools.pairwise(points):
        step = math.dist(a, b)
        if walked + step >= goal and step > 0:
            t = (goal - walked) / step
            return (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)
        walked += step
    return points[-1]


def lane_anchors(trace: Trace, first: int, last: int) -> list[Point]:
    """Places for a region's number along its longest boustrophedon stretch, best first
    (none if the region has no boustrophedon leg)."""
    best: list[Point] = []
    best_length = 0.0
    run: list[Point] = []
    length = 0.0
    for i in range(first, last):
        if trace.kinds[i] != "boustrophedon":
            run, length = [], 0.0
            continue
        run = run or [trace.points[i]]
        run.append(trace.points[i + 1])
        length += math.dist(trace.points[i], trace.points[i + 1])
        if length > best_length:
            best, best_length = list(run), length
    if not best:
        return []
    return [_along(best, f) for f in _NUMBER_AT]


def _legend(image: Image.Image, top: int) -> None:
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=_LEGEND_FONT_PX)
    for x, row, label, colour, style in _legend_layout(image.width):
        y = top + 6 + row * LEGEND_ROW_PX
        cy = y + 8
        if style == "box":
            draw.rectangle([x, y, x + 18, y + 16], fill=colour, outline=TEXT)
        elif style == "dot":
            draw.ellipse([x + 3, cy - 6, x + 15, cy + 6], fill=colour)
        elif style == "dash":
            for sx in (0, 12):
                draw.line([(x + sx, cy), (x + sx + 6, cy)], fill=colour, width=4)
        elif style == "number":
            draw.rounded_rectangle([x, y, x + 18, y + 16], radius=3, fill=FREE,
                                   outline=colour, width=2)
            draw.text((x + 9, cy), "i", fill=colour, font=font, anchor="mm")
        else:
            draw.line([(x, cy), (x + 18, cy)], fill=colour, width=4)
        draw.text((x + 24, y), label, fill=TEXT, font=font)


def draw_run(world: WorldMap, trace: Trace, masks: CoverageMasks | None = None, *,
             starts: Sequence[Point] | None = None, ends: Sequence[Point] | None = None,
             scale: int | None = None, title: str | None = None) -> Image.Image:
    """The picture of one run; starts/ends default to the trace's region ends."""
    scale = scale or auto_scale(world)
    body = _background(world, masks, scale)
    image = Image.new("RGB", (body.width, body.height + legend_height(body.width)), FREE)
    image.paste(body, (0, 0))
    canvas = _Canvas(world, image, scale)
    stretches = _stretches(trace)
    # Backtracking last: its dashes let the lanes under it show through.
    for kind in ("boustrophedon", "boundary", "backtracking"):
        for k, points in stretches:
            if k == kind:
                canvas.polyline(points, k)
    if starts is None or ends is None:
        starts, ends = trace.region_ends()
    _regions(canvas, trace, starts, ends)
    if title:
        font = ImageFont.load_default(size=TITLE_FONT_PX)
        box = canvas.draw.textbbox((6, 4), title, font=font)
        canvas.draw.rectangle((0, 0, box[2] + 6, box[3] + 4), fill=FREE)
        canvas.draw.text((6, 4), title, fill=TEXT, font=font)
    _legend(image, body.height)
    return image


def _regions(canvas: _Canvas, trace: Trace, starts: Sequence[Point],
             ends: Sequence[Point]) -> None:
    """Region numbers on the lanes, then S_i / E_i dots and their labels."""
    labelled = len(starts) <= MAX_LABELLED_REGIONS
    if labelled:
        for i, (first, last) in enumerate(trace.regions(), start=1):
            places = lane_anchors(trace, first, last)
            if places:
                canvas.number(places, str(i))
    marks = [(s, e, canvas.mark(s, START_MARK), canvas.mark(e, END_MARK))
             for s, e in zip(starts, ends, strict=False)]
    if not labelled:
        return
    for i, (s, e, rs, re_) in enumerate(marks, start=1):
        canvas.label(s, f"S{i}", START_MARK, rs, below=False)
        canvas.label(e, f"E{i}", END_MARK, re_, below=True)
