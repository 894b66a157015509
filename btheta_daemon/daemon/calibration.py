"""Turn-scale calibration by touch: spin in place against an obstacle the bumper touches.

Odometry turns by (right - left) / wheel base, so an error in the wheel base (the effective
one depends on where the tyres grip) or in the counts per millimetre (worn tyres, the
`encoder_scale` fault) makes every estimated turn a fixed factor too large or too small.
That heading error grows with the net rotation (each loop around an obstacle adds the
factor minus one times 360 degrees) and no touch sensor ever corrects it.

A robot touching an obstacle and turning in place keeps its centre, so the contact point is
fixed; each bumper switch opens and closes at the same true headings on every revolution.
The odometry heading between two occurrences of the same switch transition is therefore
exactly one true revolution: their ratio to 2 pi is the turn scale. Comparing a transition
with the same transition (not with its opposite) also cancels the switches' hysteresis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from btheta_daemon.daemon.primitives import (
    FRAME_PERIOD,
    STOP,
    MotionParams,
    Settle,
    WheelCommand,
    to_wheels,
)
from btheta_daemon.pose import Pose, wrap_angle

# Bumper switch states (left, right) while touching.
Switches = tuple[bool, bool]
# Scales outside this range are not a calibration but a misread (slip, a moving obstacle).
MIN_SCALE = 0.8
MAX_SCALE = 1.25
# Two estimates of one spin must agree this well, or the spin is not trusted (relative).
AGREEMENT = 0.004
# How far past one revolution the spin may go looking for the repeated transitions: the
# bumper spans about 170 degrees (spec p. 5 drawing), so the last switch to open repeats
# within 360 degrees times the largest scale plus that span.
SPIN_LIMIT = 2.0 * math.pi * MAX_SCALE + math.radians(180.0)


@dataclass(frozen=True, slots=True)
class Transition:
    """A bumper switch change seen while spinning, at this unwrapped odometry heading.

    width: the odometry turn of the frame it was seen in; the switch changed somewhere
    within width / 2 of heading (frames are the only clock the switches have)."""

    before: Switches
    after: Switches
    heading: float
    width: float = 0.0


@dataclass(frozen=True, slots=True)
class _Estimate:
    """One transition seen twice: the scale its midpoints give and the range its frames
    allow."""

    scale: float
    low: float
    high: float


def _estimates(transitions: list[Transition]) -> list[_Estimate]:
    out: list[_Estimate] = []
    for i, first in enumerate(transitions):
        for later in transitions[i + 1:]:
            if (later.before, later.after) == (first.before, first.after):
                turn = abs(later.heading - first.heading)
                slack = (first.width + later.width) / 2.0
                out.append(_Estimate(turn / (2.0 * math.pi), (turn - slack) / (2.0 * math.pi),
                                     (turn + slack) / (2.0 * math.pi)))
                break
    return out


def scale_from(transitions: list[Transition]) -> float | None:
    """The turn scale from one spin's transitions, or None if they do not tell it.

    Each transition seen twice gives one estimate (odometry turn between them over 2 pi);
    at least two estimates are needed and they must agree within AGREEMENT. Where every
    estimate's frames allow the nominal scale 1, the spin has not measured an error and 1
    is kept: adopting the midpoints' mean instead adds up to a frame's turn per revolution
    of error to a robot that had none (a 2.8e-4 scale, 9 mrad of heading after paper-400-03's
    boundary loops, the lanes by a wall 5 cm off their neighbours: 99.85 -> 98.91 %).
    Otherwise the mean, kept within the range all estimates allow.
    """
    good = [e for e in _estimates(transitions) if MIN_SCALE <= e.scale <= MAX_SCALE]
    scales = [e.scale for e in good]
    if len(good) < 2 or max(scales) - min(scales) > AGREEMENT * min(scales):
        return None
    low, high = max(e.low for e in good), min(e.high for e in good)
    if low <= 1.0 <= high:
        return 1.0
    mean = sum(scales) / len(scales)
    return min(max(mean, low), high) if low <= high else mean


class SpinCalibration:
    """Turn in place counter-clockwise past one revolution, recording switch transitions.

    The controller sets `switches` before each step. Ends (None) once the robot stands still
    again; `scale` is then the measured turn scale, or None when the spin told nothing.
    """

    def __init__(self, params: MotionParams) -> None:
        self._p = params
        self.switches: Switches = (False, False)
        self._last: Switches | None = None
        self._last_theta: float | None = None
        self._turned = 0.0
        self._omega = 0.0
        self._settle: Settle | None = None
        self.transitions: list[Transition] = []
        self.scale: float | None = None

    def hold(self) -> None:
        """The wheels were stopped from outside: ramp up again from rest."""
        self._omega = 0.0

    def step(self, pose: Pose) -> WheelCommand | None:
        if self._settle is not None:
            return None if self._settle.step(pose) is None else STOP
        self._watch(pose)
        if self._turned >= SPIN_LIMIT or self._complete():
            self.scale = scale_from(self.transitions)
            self._settle = Settle(self._p.settle_frames)
            self._settle.step(pose)
            return STOP
        p = self._p
        top = 2.0 * p.calibration_turn_speed / p.wheel_base
        self._omega = min(top, self._omega + p.angular_accel * FRAME_PERIOD)
        return to_wheels(0.0, self._omega, p.wheel_base)

    def _watch(self, pose: Pose) -> None:
        if self._last_theta is not None:
            step = wrap_angle(pose.theta - self._last_theta)
            if self._last is not None and self.switches != self._last:
                # The switch changed somewhere during this frame's turn: take the middle.
                self.transitions.append(Transition(self._last, self.switches,
                                                   self._turned + step / 2.0, abs(step)))
            self._turned += step
        self._last_theta = pose.theta
        self._last = self.switches

    def _complete(self) -> bool:
        """Two different transitions have each been seen a second time (two estimates)."""
        kinds = [(t.before, t.after) for t in self.transitions]
        repeated = {k for i, k in enumerate(kinds) if k in kinds[:i]}
        return len(repeated) >= 2
