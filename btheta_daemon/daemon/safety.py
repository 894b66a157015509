"""Sans-IO safety supervisor: decides, frame by frame, whether the wheels may turn.

The robot has no watchdog of its own (a dead link leaves the last drive command running), so
the daemon holds every motion decision behind this supervisor. It is fed each decoded stream
frame with the time it arrived and the wheel command about to be sent, plus periodic link
checks from a timer; it answers with a Verdict: may the wheels move, which events to log and
act on, and whether the run must end. It reads packet values by id (the SensorFrame
`values` contract) so it works the same for both robot models.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

from btheta_daemon.daemon.primitives import STOP, WheelCommand

# Packet ids (Create 2 OI spec pp. 23-32; the same ids on the Create 1).
PKT_BUMPS_DROPS = 7
PKT_CLIFFS = (9, 10, 11, 12)  # left, front left, front right, right
PKT_OVERCURRENTS = 14
PKT_CHARGE = 25
PKT_CAPACITY = 26
PKT_STASIS = 58
# Packet 7 bits 2/3: wheel drop right/left (spec p. 24); bit 4 is the Create 1 caster drop.
WHEEL_DROP_MASK = 0b0000_1100
CASTER_DROP_MASK_C1 = 0b0001_0000
# Packet 14 bits 3/4: right/left wheel overcurrent (spec p. 25; same bits on the Create 1).
WHEEL_OVERCURRENT_MASK = 0b0001_1000
# Packet 58: bit 0 set (toggling) = forward progress, bit 1 = sensor dirty or disabled
# (spec p. 32 and p. 38).
STASIS_PROGRESS = 0x01
STASIS_DISABLED = 0x02
# The most one frame adds to the time driven without progress, s: a gap in the stream (a
# lost link) is not time spent pushing.
MAX_STALL_STEP = 0.05


class EventKind(enum.StrEnum):
    CLIFF = "cliff"
    WHEEL_DROP = "wheel_drop"
    OVERCURRENT = "overcurrent"
    LINK_SILENT = "link_silent"
    LINK_RESTORED = "link_restored"
    LINK_LOST = "link_lost"
    STUCK = "stuck"
    LOW_BATTERY = "low_battery"
    CLEARED = "cleared"


@dataclass(frozen=True, slots=True)
class SafetyEvent:
    kind: EventKind
    time: float
    detail: str
    fatal: bool = False


@dataclass(frozen=True, slots=True)
class SafetyParams:
    """Thresholds; each default says where it comes from."""

    # Seven missed 15 ms frames: far beyond jitter, short enough that a runaway robot
    # travels under 4 cm at 0.3 m/s before we notice.
    silent_after: float = 0.1
    # A link silent this long will not come back by itself: end the run.
    lost_after: float = 5.0
    # A cliff that does not clear for this long: the robot cannot get away from the edge
    # (lifted, or every way off is a drop): end the run rather than back off forever.
    cliff_limit: float = 10.0
    # Commanded forward but the stasis wheel reports no progress this long: stuck. Short,
    # because the boundary follower's drives are short (0.1-0.3 s at boundary speed) and a
    # robot wedged where no bumper switch closes (a contact beside it) must be noticed
    # within one drive, before its encoders run away.
    stuck_after: float = 0.3
    # Only a command at least this fast (mm/s, both wheels) must show progress: a creeping
    # wheel at the end of a profile may be below what the stasis sensor notices.
    stuck_min_speed: int = 40
    # This many stuck events within stuck_window seconds: the robot is wedged where its
    # touch sensors cannot tell the planner. End the run with its state saved instead of
    # pushing against the wedge forever. Measured: a wedged run on paper-300-01 got one
    # every ~7 s for 3 h until the battery ran low; healthy runs a few an hour; but a robot
    # squeezing through a gap barely wider than itself (paper-400-02, between the ellipse
    # and the wall) gets one every 5 s for a minute or two while it crawls on: 10 in 2 min
    # ended that run at 22.6 %.
    stuck_repeats: int = 40
    stuck_window: float = 600.0
    # Below this share of capacity the robot must still be able to reach its dock.
    low_battery: float = 0.10
    # Battery readings wander a little; require the low value this long.
    battery_hold: float = 2.0
    stasis: bool = False  # Create 2 only: packet 58 exists


@dataclass(frozen=True, slots=True)
class Verdict:
    motion_allowed: bool
    events: tuple[SafetyEvent, ...] = ()
    end_run: bool = False


# The verdicts of frames without events, by (motion_allowed, end_run).
_QUIET = {(allowed, end): Verdict(allowed, (), end)
          for allowed in (False, True) for end in (False, True)}


class SafetySupervisor:
    """Tracks hazards; `motion_allowed` is False while any hazard holds."""

    def __init__(self, params: SafetyParams) -> None:
        self._p = params
        self._hazards: dict[EventKind, str] = {}
        self._last_frame: float | None = None
        self._silent = False
        self._lost = False
        # Seconds driven forward without the stasis sensor seeing progress, since it last
        # did (turns in between do not reset it), and the frame time it was last updated.
        self._stalled = 0.0
        self._stasis_at: float | None = None
        self._low_since: float | None = None
        self._cliff_since: float | None = None
        self._stuck_reported = False
        self._stuck_times: deque[float] = deque()
        self.end_reason: str | None = None

    @property
    def stalled(self) -> float:
        """Seconds driven forward without progress since the stasis sensor last saw some."""
        return self._stalled

    @property
    def motion_allowed(self) -> bool:
        return not self._hazards and not self._silent and self.end_reason is None

    def permit(self, command: WheelCommand) -> WheelCommand:
        """The command that may actually be sent this frame.

        Over a cliff the only motion allowed is backwards, away from the edge (the cliff
        sensors sit at the front; Safe mode allows it too, spec p. 7); any other hazard, a
        silent link or an ended run: STOP.
        """
        if self.motion_allowed:
            return command
        only_cliff = set(self._hazards) == {EventKind.CLIFF}
        if (only_cliff and not self._silent and self.end_reason is None
                and command.right < 0 and command.left < 0):
            return command
        return STOP

    def start_link(self, now: float) -> None:
        """The stream has been requested; silence is measured from now."""
        self._last_frame = now

    def on_frame(self, values: Mapping[int, int], now: float,
                 command: WheelCommand) -> Verdict:
        """A valid stream frame arrived at `now`; `command` is what motion wants to send."""
        events: list[SafetyEvent] = []
        self._last_frame = now
        if self._silent:
            self._silent = False
            events.append(SafetyEvent(EventKind.LINK_RESTORED, now, "stream frames again"))
        self._check_hazards(values, now, events)
        self._check_stasis(values, now, command, events)
        self._check_battery(values, now, events)
        return self._verdict(events)

    def check_link(self, now: float) -> Verdict:
        """Called from a timer between frames: is the stream still alive?"""
        events: list[SafetyEvent] = []
        if self._last_frame is not None:
            quiet = now - self._last_frame
            if quiet > self._p.silent_after and not self._silent:
                self._silent = True
                events.append(SafetyEvent(EventKind.LINK_SILENT, now,
                                          f"no valid frame for {quiet * 1000:.0f} ms"))
            if quiet > self._p.lost_after and not self._lost:
                self._lost = True
                self._end(f"no valid frame for {quiet:.1f} s")
                events.append(SafetyEvent(EventKind.LINK_LOST, now,
                                          f"no valid frame for {quiet:.1f} s", fatal=True))
        return self._verdict(events)

    def end(self, reason: str) -> None:
        """Something outside the supervisor ended the run; hold the wheels from now on."""
        self._end(reason)

    def _end(self, reason: str) -> None:
        if self.end_reason is None:
            self.end_reason = reason

    def _verdict(self, events: list[SafetyEvent]) -> Verdict:
        allowed, end_run = self.motion_allowed, self.end_reason is not None
        if not events:  # nearly every frame: one of four shared verdicts
            return _QUIET[allowed, end_run]
        return Verdict(allowed, tuple(events), end_run)

    def _check_hazards(self, values: Mapping[int, int], now: float,
                       events: list[SafetyEvent]) -> None:
        get = values.get
        if not (self._hazards or get(9, 0) or get(10, 0) or get(11, 0) or get(12, 0)
                or get(PKT_BUMPS_DROPS, 0) & (WHEEL_DROP_MASK | CASTER_DROP_MASK_C1)
                or get(PKT_OVERCURRENTS, 0) & WHEEL_OVERCURRENT_MASK):
            self._cliff_since = None  # no hazard before or now: nothing to report
            return
        found: dict[EventKind, str] = {}
        cliffs = [pid for pid in PKT_CLIFFS if values.get(pid, 0)]
        if cliffs:
            found[EventKind.CLIFF] = "cliff sensor(s) " + ",".join(map(str, cliffs))
        drops = values.get(PKT_BUMPS_DROPS, 0) & (WHEEL_DROP_MASK | CASTER_DROP_MASK_C1)
        if drops:
            found[EventKind.WHEEL_DROP] = f"wheel drop bits 0x{drops:02x}"
        over = values.get(PKT_OVERCURRENTS, 0) & WHEEL_OVERCURRENT_MASK
        if over:
            found[EventKind.OVERCURRENT] = f"wheel overcurrent bits 0x{over:02x}"
        for kind, detail in found.items():
            if kind not in self._hazards:
                fatal = kind is not EventKind.CLIFF
                events.append(SafetyEvent(kind, now, detail, fatal=fatal))
                if fatal:
                    self._end(f"{kind.value}: {detail}")
        for kind in self._hazards.keys() - found.keys():
            events.append(SafetyEvent(EventKind.CLEARED, now, f"{kind.value} cleared"))
        self._hazards = found
        self._check_cliff_time(now, events)

    def _check_cliff_time(self, now: float, events: list[SafetyEvent]) -> None:
        if EventKind.CLIFF not in self._hazards:
            self._cliff_since = None
            return
        if self._cliff_since is None:
            self._cliff_since = now
        elif now - self._cliff_since > self._p.cliff_limit and self.end_reason is None:
            detail = f"cliff for {now - self._cliff_since:.0f} s: cannot get off the edge"
            self._end(f"{EventKind.CLIFF.value}: {detail}")
            events.append(SafetyEvent(EventKind.CLIFF, now, detail, fatal=True))

    def _check_stasis(self, values: Mapping[int, int], now: float, command: WheelCommand,
                      events: list[SafetyEvent]) -> None:
        stasis = values.get(PKT_STASIS)
        slowest = self._p.stuck_min_speed
        forward = command.right >= slowest and command.left >= slowest
        since, self._stasis_at = self._stasis_at, now
        if not self._p.stasis or stasis is None or stasis & STASIS_DISABLED:
            self._stalled, self._stuck_reported = 0.0, False
            return
        if stasis & STASIS_PROGRESS:
            self._stalled, self._stuck_reported = 0.0, False
            return
        if not forward:
            # A turn between two drives re-arms the report but forgives nothing: a robot
            # wedged where no switch closes makes no progress drive after short drive, each
            # shorter than stuck_after (the boundary follower's steps take 0.1-0.3 s).
            self._stuck_reported = False
            return
        if since is not None:
            self._stalled += min(now - since, MAX_STALL_STEP)
        if self._stalled > self._p.stuck_after and not self._stuck_reported:
            self._stuck_reported = True
            events.append(SafetyEvent(EventKind.STUCK, now,
                                      f"driving forward without progress for "
                                      f"{self._stalled:.1f} s"))
            self._check_wedged(now, events)

    def _check_wedged(self, now: float, events: list[SafetyEvent]) -> None:
        times = self._stuck_times
        times.append(now)
        while times and now - times[0] > self._p.stuck_window:
            times.popleft()
        if len(times) >= self._p.stuck_repeats:
            detail = (f"wedged: {len(times)} times without progress in "
                      f"{self._p.stuck_window:.0f} s; free the robot and start the run again")
            self._end(f"{EventKind.STUCK.value}: {detail}")
            events.append(SafetyEvent(EventKind.STUCK, now, detail, fatal=True))

    def _check_battery(self, values: Mapping[int, int], now: float,
                       events: list[SafetyEvent]) -> None:
        charge, capacity = values.get(PKT_CHARGE), values.get(PKT_CAPACITY)
        if charge is None or not capacity:
            return
        if charge / capacity >= self._p.low_battery:
            self._low_since = None
            return
        if self._low_since is None:
            self._low_since = now
        elif now - self._low_since >= self._p.battery_hold and self.end_reason is None:
            detail = f"battery at {100 * charge / capacity:.0f} % ({charge}/{capacity} mAh)"
            self._end(f"low battery: {detail}")
            events.append(SafetyEvent(EventKind.LOW_BATTERY, now, detail, fatal=True))


def battery_fraction(values: Mapping[int, int]) -> float | None:
    """Charge over capacity (packets 25/26), None when the frame lacks them."""
    charge, capacity = values.get(PKT_CHARGE), values.get(PKT_CAPACITY)
    if charge is None or not capacity:
        return None
    return charge / capacity
