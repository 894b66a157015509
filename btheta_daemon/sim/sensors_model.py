"""Where the simulated Create's sensors sit and what they read: IR wall / light bumper, cliffs.

The OI gives no sensor positions or signal curves; the figures here are plausible ones,
chosen so a controller sees what a real robot shows it: a signal that rises steeply as a
wall approaches, bits set within a few centimetres, cliff bits from the map's cliff layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from btheta_daemon.sim.world import WorldMap

# Light bumper sensors, in packet 45's bit order (spec p. 31): left, front left, centre
# left, centre right, front right, right; radians from the heading (CCW positive), each
# looking radially outwards from the bumper rim.
LIGHT_BUMP_ANGLES = tuple(math.radians(a) for a in (65.0, 38.0, 12.0, -12.0, -38.0, -65.0))
# The wall sensor is the right light bumper (spec p. 23: "equivalent to Light Bumper
# Right"); on the Create 1 the same right-side IR sensor.
WALL_ANGLE = LIGHT_BUMP_ANGLES[5]
# IR signal vs distance d from the rim: FULL * (D0 / (d + D0))^2, an inverse-square
# falloff that saturates at contact; nothing beyond IR_RANGE. m.
IR_FULL = 4095  # light bump signal range 0..4095 (spec p. 31)
IR_D0 = 0.02
IR_RANGE = 0.25
# A light bumper bit is set when the obstacle is nearer than this (signal > ~330), m.
IR_BIT_DISTANCE = 0.05
# Wall signal (27) range 0..1023 (spec p. 28): the right sensor's signal scaled down.
WALL_SIGNAL_DIVISOR = 4
# Margin (pixels) of a ray's bounding box beyond its end: the cell walk accumulates
# rounding of ~1e-14 px; anything much larger than that and far below a pixel will do.
BOX_SLACK = 1e-6
# Cliff sensors, in packet order 9..12 (left, front left, front right, right): angle from
# the heading and distance from the centre, m; they look down just inside the bumper.
CLIFF_SENSORS = tuple((math.radians(a), 0.14) for a in (60.0, 20.0, -20.0, -60.0))
# Cliff signals 0..4095 (spec p. 29): a light floor reflects a lot, a drop almost nothing.
CLIFF_FLOOR_SIGNAL = 2400
CLIFF_DROP_SIGNAL = 12


def ir_signal(distance: float) -> int:
    """The light bump signal for an obstacle at distance (m) in front of the sensor."""
    if distance >= IR_RANGE:
        return 0
    ratio = IR_D0 / (max(distance, 0.0) + IR_D0)
    return min(IR_FULL, round(IR_FULL * ratio * ratio))


@dataclass(frozen=True, slots=True)
class IrReading:
    """One IR sensor: its signal (0..4095) and whether it counts as a detection."""

    signal: int
    detected: bool


NOTHING_SEEN = IrReading(0, False)
# Readings by (signal, detected): a few thousand at most, each built once.
_READINGS: dict[tuple[int, bool], IrReading] = {}


def _reading(reach: float) -> IrReading:
    """The reading of an obstacle `reach` in front of a sensor (within IR_RANGE)."""
    key = (ir_signal(reach), reach < IR_BIT_DISTANCE)
    reading = _READINGS.get(key)
    if reading is None:
        reading = _READINGS[key] = IrReading(*key)
    return reading


class IrCaster:
    """Casts IR rays through the occupancy grid (exact cell traversal, Amanatides-Woo).

    Pure Python over a list-of-lists copy of the grid: a ray of IR_RANGE crosses only a
    handful of pixels, far cheaper than a numpy call per ray at 200x real time.
    """

    def __init__(self, world: WorldMap,
                 lower_grid: Sequence[Sequence[float]] | None = None) -> None:
        # lower_grid[iy + 1][ix + 1]: a lower bound (pixels) of the clearance anywhere in
        # pixel (ix, iy), padded by one pixel (sim/geometry.py Clearance.lower_grid); it
        # lets a sensor far from every wall skip its ray.
        self._lower = lower_grid
        # One occupied pixel of padding all round (outside the image is occupied): a ray that
        # starts inside the image stops on it at the latest, so the walk needs no bounds test.
        padded = np.pad(world.occupied, 1, constant_values=True)
        self._occ: list[list[bool]] = padded.tolist()
        self._w, self._h = world.width_px, world.height_px
        # Occupied pixels in padded rows < i, columns < j, at i * (width + 3) + j: the count
        # in any box in four lookups, so a ray whose whole bounding box is free is a miss
        # without the walk.
        counts = np.zeros((padded.shape[0] + 1, padded.shape[1] + 1), dtype=np.int64)
        counts[1:, 1:] = padded.cumsum(axis=0).cumsum(axis=1)
        self._stride = counts.shape[1]
        self._counts: list[int] = counts.ravel().tolist()
        self._ox, self._oy = world.origin
        self._res = world.resolution
        self._last_pose: tuple[float, float, float] | None = None
        self._last: tuple[IrReading, ...] = ()
        self._nothing: tuple[IrReading, ...] = ()  # NOTHING_SEEN for each sensor, one tuple
        self._heading = math.nan  # never equal: the first call works the directions out
        self._angles: tuple[float, ...] = ()
        self._unit: list[tuple[float, float]] = []

    def ray(self, x: float, y: float, dx: float, dy: float, max_range: float) -> float:
        """Distance (m) from (x, y) along the unit vector (dx, dy) to the first occupied
        square, or inf if there is none within max_range; 0 if (x, y) lies in one."""
        res = self._res
        u, v = (x - self._ox) / res, (y - self._oy) / res
        ix, iy = math.floor(u), math.floor(v)
        occ = self._occ
        if not (0 <= ix < self._w and 0 <= iy < self._h) or occ[iy + 1][ix + 1]:
            return 0.0
        limit = max_range / res
        # Strictly beyond: a square exactly at the limit is still a hit (the walk's t <= limit).
        if self._lower is not None and self._lower[iy + 1][ix + 1] > limit:
            return math.inf
        # Every pixel the walk can enter at t <= limit holds a point of the ray up to the
        # limit (a hair beyond, for the walk's rounding): none occupied, no hit.
        reach = limit + BOX_SLACK
        if self._box_free(ix, iy, u + reach * dx, v + reach * dy, dx >= 0.0, dy >= 0.0):
            return math.inf
        return self._walk(u, v, ix, iy, dx, dy, limit) * res

    def _box_free(self, ix: int, iy: int, eu: float, ev: float, east: bool,
                  north: bool) -> bool:
        """True if no pixel from (ix, iy) to the one holding (eu, ev), give or take
        BOX_SLACK, is occupied (False also when the box leaves the padded grid)."""
        if east:
            j0, j1 = ix, math.floor(eu + BOX_SLACK)
        else:
            j0, j1 = math.floor(eu - BOX_SLACK), ix
        if north:
            i0, i1 = iy, math.floor(ev + BOX_SLACK)
        else:
            i0, i1 = math.floor(ev - BOX_SLACK), iy
        if j0 < -1 or j1 > self._w or i0 < -1 or i1 > self._h:
            return False
        counts, stride = self._counts, self._stride
        top, bottom = (i1 + 2) * stride, (i0 + 1) * stride
        return not (counts[top + j1 + 2] - counts[bottom + j1 + 2]
                    - counts[top + j0 + 1] + counts[bottom + j0 + 1])

    def read(self, x: float, y: float, theta: float, angle: float, rim: float) -> IrReading:
        """What an IR sensor on the rim (radius rim) looking along theta + angle reads."""
        dx, dy = math.cos(theta + angle), math.sin(theta + angle)
        reach = self.ray(x + rim * dx, y + rim * dy, dx, dy, IR_RANGE)
        if reach >= IR_RANGE:
            return NOTHING_SEEN
        return _reading(reach)

    def read_all(self, x: float, y: float, theta: float, angles: tuple[float, ...],
                 rim: float, free: float) -> tuple[IrReading, ...]:
        """All IR sensors; free (a lower bound of the centre's clearance) lets the robot
        skip the rays when no obstacle is within range of any sensor, and a robot that has
        not moved (pushing, stopped) reuses its last readings. Either way the same tuple
        as last time means the same readings (callers may skip writing them again)."""
        if free >= rim + IR_RANGE:
            if len(self._nothing) != len(angles):
                self._nothing = (NOTHING_SEEN,) * len(angles)
            return self._nothing
        pose = (x, y, theta)
        if pose != self._last_pose or len(self._last) != len(angles):
            self._last = self._cast_all(x, y, rim, self._directions(theta, angles))
            self._last_pose = pose
        return self._last

    def _cast_all(self, x: float, y: float, rim: float,
                  directions: list[tuple[float, float]]) -> tuple[IrReading, ...]:
        """read() for each direction: ray() and _box_free() inlined, the same arithmetic
        in the same order (a frame near a wall casts all six; the calls cost more than
        the walks)."""
        res, ox, oy, w, h = self._res, self._ox, self._oy, self._w, self._h
        occ, lower = self._occ, self._lower
        counts, stride = self._counts, self._stride
        limit = IR_RANGE / res
        reach = limit + BOX_SLACK
        readings: list[IrReading] = []
        for dx, dy in directions:
            u, v = (x + rim * dx - ox) / res, (y + rim * dy - oy) / res
            ix, iy = math.floor(u), math.floor(v)
            if not (0 <= ix < w and 0 <= iy < h) or occ[iy + 1][ix + 1]:
                readings.append(_reading(0.0))
                continue
            if lower is not None and lower[iy + 1][ix + 1] > limit:
                readings.append(NOTHING_SEEN)
                continue
            eu, ev = u + reach * dx, v + reach * dy
            if dx >= 0.0:
                j0, j1 = ix, math.floor(eu + BOX_SLACK)
            else:
                j0, j1 = math.floor(eu - BOX_SLACK), ix
            if dy >= 0.0:
                i0, i1 = iy, math.floor(ev + BOX_SLACK)
            else:
                i0, i1 = math.floor(ev - BOX_SLACK), iy
            if not (j0 < -1 or j1 > w or i0 < -1 or i1 > h):
                top, bottom = (i1 + 2) * stride, (i0 + 1) * stride
                if not (counts[top + j1 + 2] - counts[bottom + j1 + 2]
                        - counts[top + j0 + 1] + counts[bottom + j0 + 1]):
                    readings.append(NOTHING_SEEN)
                    continue
            t = self._walk(u, v, ix, iy, dx, dy, limit) * res
            if t >= IR_RANGE:
                readings.append(NOTHING_SEEN)
                continue
            # _reading(t), inlined.
            ratio = IR_D0 / (max(t, 0.0) + IR_D0)
            key = (min(IR_FULL, round(IR_FULL * ratio * ratio)), t < IR_BIT_DISTANCE)
            reading = _READINGS.get(key)
            if reading is None:
                reading = _READINGS[key] = IrReading(*key)
            readings.append(reading)
        return tuple(readings)

    def _walk(self, u: float, v: float, ix: int, iy: int, dx: float, dy: float,
              limit: float) -> float:
        """ray()'s cell walk from pixel (ix, iy): the ray parameter (pixels) of the first
        occupied square, or inf beyond limit."""
        occ = self._occ
        # Per axis: the step, the ray parameter of the first cell border, and the
        # parameter per cell.
        if dx > 1e-12:
            step_x, next_x, delta_x = 1, (ix + 1 - u) / dx, 1.0 / dx
        elif dx < -1e-12:
            step_x, next_x, delta_x = -1, (ix - u) / dx, -1.0 / dx
        else:
            step_x, next_x, delta_x = 0, math.inf, math.inf
        if dy > 1e-12:
            step_y, next_y, delta_y = 1, (iy + 1 - v) / dy, 1.0 / dy
        elif dy < -1e-12:
            step_y, next_y, delta_y = -1, (iy - v) / dy, -1.0 / dy
        else:
            step_y, next_y, delta_y = 0, math.inf, math.inf
        ix += 1
        iy += 1
        while True:
            if next_x < next_y:
                t = next_x
                ix += step_x
                next_x += delta_x
            else:
                t = next_y
                iy += step_y
                next_y += delta_y
            if t > limit:
                return math.inf
            if occ[iy][ix]:
                return t

    def _directions(self, theta: float, angles: tuple[float, ...]
                    ) -> list[tuple[float, float]]:
        """The unit vector of theta + each angle, kept while the heading stays exactly the
        same (a robot driving straight, tick after tick)."""
        if theta != self._heading or angles != self._angles:
            self._unit = [(math.cos(theta + angle), math.sin(theta + angle))
                          for angle in angles]
            self._heading, self._angles = theta, angles
        return self._unit


def cliff_flags(world: WorldMap, x: float, y: float, theta: float) -> tuple[bool, ...]:
    """The four cliff sensors over the map's cliff layer (all False without one)."""
    layer = world.cliff
    if layer is None:
        return (False, False, False, False)
    flags = []
    ox, oy = world.origin
    res = world.resolution
    height, width = layer.shape
    for angle, reach in CLIFF_SENSORS:
        px = x + reach * math.cos(theta + angle)
        py = y + reach * math.sin(theta + angle)
        ix, iy = math.floor((px - ox) / res), math.floor((py - oy) / res)
        flags.append(0 <= ix < width and 0 <= iy < height and bool(layer[iy, ix]))
    return tuple(flags)
