"""Plausibility checks on stream frames the StreamParser accepted: the checksum is not enough.

The OI's checksum is an 8-bit sum, so two bit flips that cancel (the same bit flipped up in
one byte and down in another; any two flips of bit 7) pass it. At 1 % corrupted bytes
about one accepted frame in a thousand is wrong that way (measured: 30 of 23329 with
corrupt=0.01, drop=0.01). The guard rejects what cannot be true: bits the spec leaves 0,
values out of their range, a capacity that changed, encoder counts that moved further than
the wheels can in the time (0.5 m/s, spec p. 13). A NEW hazard (wheel drop, cliff,
overcurrent, bump) in a frame is held as suspect: the caller stops the wheels for that frame
and waits for the next frame to confirm it before acting on it, so a double flip cannot
end a run, and a real hazard still stops the wheels within one frame. An overcurrent
(which vanishes once the wheel stops) is confirmed at once by its wheel's encoder standing
still while driven, else by showing again within REPEAT_WINDOW after a refutation.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from operator import itemgetter, le

from btheta_daemon.daemon.primitives import FRAME_PERIOD, STOP, WheelCommand
from btheta_daemon.oi.odometry import COUNTS_PER_MM
from btheta_daemon.oi.packets import RobotModel

# Largest value of each packet the spec allows (Create 2 OI spec pp. 23-32): 7 bumps and
# drops (bits 0-3; bit 4 the Create 1's caster), 9-12 cliffs 0/1, 14 overcurrents (5
# bits), 21 charging state 0-5, 35 OI mode 0-3 (+1: robots reporting mode + 1), 45 light
# bumper (6 bits), 58 stasis (2 bits).
MAXIMA: dict[int, int] = {9: 1, 10: 1, 11: 1, 12: 1, 14: 0x1F, 21: 5, 35: 4, 45: 0x3F,
                          58: 3}
BUMPS_MAX = {"create2": 0x0F, "create1": 0x1F}
# Packet 7 bump bits (0, 1) and wheel drop bits (2, 3, 4), packet 14 wheel overcurrent
# bits (3, 4); the cliffs are packets 9-12 (_hazards reads them one by one).
_BUMP_BITS = 0x03
_DROP_BITS = 0x1C
_OVERCURRENT_BITS = 0x18
_OC_RIGHT, _OC_LEFT = 0x08, 0x10
# Encoder counts per frame at the OI's 500 mm/s limit over 15 ms, doubled for jitter.
MAX_COUNTS_PER_FRAME = 2 * 500 * FRAME_PERIOD * COUNTS_PER_MM
# Create 1: distance (19) mm and angle (20) degrees per frame at 500 mm/s, doubled.
MAX_MM_PER_FRAME = 15.0
MAX_DEG_PER_FRAME = 10.0
# Battery charge cannot change by more than this between frames (mAh), nor the voltage
# (mV: the pack's resistance times a stall current step is a few hundred mV).
MAX_CHARGE_STEP = 5
MAX_VOLTAGE_STEP = 2000
# A suspect hazard that vanished and shows again within this long (s) is taken as real:
# chance double flips do not repeat, an overcurrent returns as soon as the wheel is driven.
REPEAT_WINDOW = 0.5
# Consecutive implausible frames after which they are believed: random corruption does not
# repeat; a real discontinuity does.
REJECT_LIMIT = 3


class Verdict(enum.Enum):
    OK = "ok"
    REJECT = "reject"  # impossible: treat as a lost frame
    SUSPECT = "suspect"  # a new hazard: stop now, act only if the next frame confirms
    REBASE = "rebase"  # implausible again and again: true after all; re-anchor odometry


_NO_HAZARDS: frozenset[str] = frozenset()


def _hazards(values: Mapping[int, int]) -> frozenset[str]:
    get = values.get
    bumps, over = get(7, 0), get(14, 0)
    cliff = get(9, 0) or get(10, 0) or get(11, 0) or get(12, 0)
    if not (bumps & (_BUMP_BITS | _DROP_BITS) or over & _OVERCURRENT_BITS or cliff):
        return _NO_HAZARDS  # nearly every frame: one shared empty set, nothing built
    found = set()
    if bumps & _BUMP_BITS:
        found.add("bump")
    if bumps & _DROP_BITS:
        found.add("drop")
    if over & _OVERCURRENT_BITS:
        found.add("overcurrent")
    if cliff:
        found.add("cliff")
    return frozenset(found)


class FrameGuard:
    """Judges each parsed frame against the spec's ranges and the last good frame."""

    def __init__(self, model: RobotModel) -> None:
        self._model: RobotModel = model
        self._bumps_max = BUMPS_MAX[model]
        self._last: Mapping[int, int] | None = None
        self._last_hazards = _NO_HAZARDS  # _hazards(self._last), kept with it
        self._last_t = 0.0
        self._suspect: frozenset[str] | None = None
        self._refuted: dict[str, float] = {}
        self._rejects = 0  # consecutive
        self.rejected = 0
        self.suspects = 0
        self.rebased = 0
        # MAXIMA's packets in one C call (a stream frame holds them all) and their limits.
        self._ranged = itemgetter(*MAXIMA)
        self._tops = tuple(MAXIMA.values())

    def reset(self) -> None:
        """After a gap (reconnect, restart): nothing to compare the next frame with."""
        self._last = None
        self._last_hazards = _NO_HAZARDS
        self._suspect = None

    def check(self, values: Mapping[int, int], now: float,
              command: WheelCommand = STOP) -> Verdict:
        """The verdict on one frame that arrived at `now` (seconds of the daemon's clock);
        `command` is the last wheel command sent."""
        if not self._plausible(values, now):
            self._rejects += 1
            if self._rejects < REJECT_LIMIT:
                self.rejected += 1
                return Verdict.REJECT
            # The same story frame after frame is no glitch (a battery recalibrated, the
            # robot reset its counters): start again from this frame.
            self.rebased += 1
            self._rejects = 0
            self._suspect = None
            self._keep(values, _hazards(values), now)
            return Verdict.REBASE
        self._rejects = 0
        seen = hazards = _hazards(values)
        if hazards and self._suspects_new(values, hazards, now, command):
            return Verdict.SUSPECT
        if self._suspect is not None:
            if "overcurrent" in hazards and self._stalled(values, command):
                hazards = hazards - {"overcurrent"}
            for hazard in self._suspect - hazards:
                # Gone once the wheels stopped: a glitch, or a hazard that only shows
                # while driving (an overcurrent); if it comes back soon, it is real.
                self._refuted[hazard] = now
        self._suspect = None
        self._keep(values, seen, now)
        return Verdict.OK

    def _suspects_new(self, values: Mapping[int, int], hazards: frozenset[str], now: float,
                      command: WheelCommand) -> bool:
        """Whether this frame shows a new hazard to hold as suspect (and holds it)."""
        if "overcurrent" in hazards and self._stalled(values, command):
            hazards = hazards - {"overcurrent"}  # confirmed by the encoder: no need to wait
        new = hazards - self._last_hazards
        if not new or self._last is None or self._suspect == hazards:
            return False
        recent = {h for h, t in self._refuted.items() if now - t <= REPEAT_WINDOW}
        if new <= recent:
            return False
        self._suspect = hazards
        self.suspects += 1
        return True

    def _keep(self, values: Mapping[int, int], hazards: frozenset[str], now: float) -> None:
        """The frame to judge the next against, and its hazards (unconfirmed ones too)."""
        self._last, self._last_hazards, self._last_t = values, hazards, now

    def _in_range(self, values: Mapping[int, int]) -> bool:
        try:
            ranged: tuple[int, ...] = self._ranged(values)
        except KeyError:  # a frame without some of MAXIMA's packets: one at a time
            for pid, top in MAXIMA.items():
                value = values.get(pid)
                if value is not None and not 0 <= value <= top:
                    return False
            return True
        return min(ranged) >= 0 and all(map(le, ranged, self._tops))

    def _plausible(self, values: Mapping[int, int], now: float) -> bool:
        get = values.get
        if get(7, 0) & ~self._bumps_max or not self._in_range(values):
            return False
        last = self._last
        if last is None:
            return True
        # Frames' worth of time since the last good frame (at least one).
        frames = max(1.0, (now - self._last_t) / FRAME_PERIOD + 1.0)
        if get(26) != last.get(26):
            return False
        if not _step_ok(get(25), last.get(25), MAX_CHARGE_STEP * frames):
            return False
        if not _step_ok(get(22), last.get(22), MAX_VOLTAGE_STEP):
            return False
        if self._model == "create2":
            limit = MAX_COUNTS_PER_FRAME * frames
            return (_counts_ok(get(43), last.get(43), limit)
                    and _counts_ok(get(44), last.get(44), limit))
        return (abs(get(19, 0)) <= MAX_MM_PER_FRAME * frames
                and abs(get(20, 0)) <= MAX_DEG_PER_FRAME * frames)

    def _stalled(self, values: Mapping[int, int], command: WheelCommand) -> bool:
        """An overcurrent bit whose wheel was driven and whose encoder did not move."""
        last = self._last
        if last is None or self._model != "create2":
            return False
        bits = values.get(14, 0)
        for bit, pid, speed in ((_OC_LEFT, 43, command.left), (_OC_RIGHT, 44, command.right)):
            if bits & bit and speed != 0 and values.get(pid) == last.get(pid):
                return True
        return False


def _step_ok(now: int | None, before: int | None, limit: float) -> bool:
    return now is None or before is None or abs(now - before) <= limit


def _counts_ok(now: int | None, before: int | None, limit: float) -> bool:
    if now is None or before is None:
        return True
    delta = ((now - before + 0x8000) & 0xFFFF) - 0x8000  # 16-bit roll-over
    return abs(delta) <= limit
