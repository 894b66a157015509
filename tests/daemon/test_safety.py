"""The safety supervisor stops the wheels within one frame of every hazard."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.daemon.primitives import WheelCommand
from btheta_daemon.daemon.safety import (
    EventKind,
    SafetyEvent,
    SafetyParams,
    SafetySupervisor,
    battery_fraction,
)

FORWARD = WheelCommand(200, 200)
DT = 0.015
QUIET: dict[int, int] = {7: 0, 9: 0, 10: 0, 11: 0, 12: 0, 14: 0, 25: 2000, 26: 2696, 58: 1}


def _supervisor(**kwargs: object) -> SafetySupervisor:
    sup = SafetySupervisor(SafetyParams(stasis=True, **kwargs))  # type: ignore[arg-type]
    sup.start_link(0.0)
    return sup


def test_quiet_frames_allow_motion() -> None:
    sup = _supervisor()
    for i in range(100):
        verdict = sup.on_frame(QUIET, i * DT, FORWARD)
        assert verdict.motion_allowed and not verdict.events and not verdict.end_run


@given(st.sampled_from([9, 10, 11, 12]))
@settings(max_examples=8, deadline=None)
def test_cliff_stops_in_the_same_frame_and_clears(pid: int) -> None:
    sup = _supervisor()
    sup.on_frame(QUIET, 0.0, FORWARD)
    verdict = sup.on_frame({**QUIET, pid: 1}, DT, FORWARD)
    assert not verdict.motion_allowed
    assert [e.kind for e in verdict.events] == [EventKind.CLIFF]
    assert not verdict.end_run  # a cliff is an edge to avoid, not the end of the run
    assert sup.permit(FORWARD).is_stop
    assert sup.permit(WheelCommand(100, -100)).is_stop
    assert sup.permit(WheelCommand(-50, -50)) == WheelCommand(-50, -50)  # backing away
    verdict = sup.on_frame(QUIET, 2 * DT, FORWARD)
    assert verdict.motion_allowed
    assert [e.kind for e in verdict.events] == [EventKind.CLEARED]


@given(st.sampled_from([0x04, 0x08, 0x0C, 0x10]), st.integers(0, 3))
@settings(max_examples=16, deadline=None)
def test_wheel_drop_stops_and_ends_the_run(bits: int, bumps: int) -> None:
    sup = _supervisor()
    verdict = sup.on_frame({**QUIET, 7: bits | bumps}, DT, FORWARD)
    assert not verdict.motion_allowed and verdict.end_run
    assert verdict.events[0].kind is EventKind.WHEEL_DROP and verdict.events[0].fatal
    assert sup.permit(WheelCommand(-50, -50)).is_stop
    # Once ended, the wheels stay stopped even when the hazard goes away.
    assert not sup.on_frame(QUIET, 2 * DT, FORWARD).motion_allowed
    assert sup.permit(FORWARD).is_stop


@given(st.sampled_from([0x08, 0x10, 0x18]))
@settings(max_examples=6, deadline=None)
def test_wheel_overcurrent_stops(bits: int) -> None:
    sup = _supervisor()
    verdict = sup.on_frame({**QUIET, 14: bits}, DT, FORWARD)
    assert not verdict.motion_allowed and verdict.end_run
    assert verdict.events[0].kind is EventKind.OVERCURRENT


def test_brush_overcurrent_is_not_a_wheel_hazard() -> None:
    sup = _supervisor()
    assert sup.on_frame({**QUIET, 14: 0x05}, DT, FORWARD).motion_allowed


def test_bumps_alone_are_not_hazards() -> None:
    sup = _supervisor()
    assert sup.on_frame({**QUIET, 7: 0x03}, DT, FORWARD).motion_allowed


def test_silent_link_stops_then_recovers_then_is_lost() -> None:
    sup = _supervisor(silent_after=0.1, lost_after=1.0)
    sup.on_frame(QUIET, 0.0, FORWARD)
    assert sup.check_link(0.09).motion_allowed
    verdict = sup.check_link(0.11)
    assert not verdict.motion_allowed
    assert sup.permit(FORWARD).is_stop and sup.permit(WheelCommand(-50, -50)).is_stop
    assert [e.kind for e in verdict.events] == [EventKind.LINK_SILENT]
    assert not sup.check_link(0.12).events  # reported once
    verdict = sup.on_frame(QUIET, 0.2, FORWARD)
    assert verdict.motion_allowed
    assert [e.kind for e in verdict.events] == [EventKind.LINK_RESTORED]
    sup.check_link(0.35)
    verdict = sup.check_link(1.3)
    assert verdict.end_run and not verdict.motion_allowed
    assert EventKind.LINK_LOST in [e.kind for e in verdict.events]


def test_stuck_is_reported_once_when_driving_forward_without_progress() -> None:
    sup = _supervisor(stuck_after=1.0)
    events: list[SafetyEvent] = []
    for i in range(200):
        events += sup.on_frame({**QUIET, 58: 0}, i * DT, FORWARD).events
    assert [e.kind for e in events] == [EventKind.STUCK]
    assert sup.motion_allowed  # reported; the runner decides what to do


def test_no_stuck_while_turning_or_dirty_or_progressing() -> None:
    sup = _supervisor(stuck_after=0.5)
    events: list[SafetyEvent] = []
    for i in range(200):
        events += sup.on_frame({**QUIET, 58: 0}, i * DT, WheelCommand(100, -100)).events
        events += sup.on_frame({**QUIET, 58: 2}, i * DT, FORWARD).events
    for i in range(200, 400):
        events += sup.on_frame({**QUIET, 58: i % 2}, i * DT, FORWARD).events
    assert events == []


def _short_drives(sup: SafetySupervisor, drives: int, progress: bool = False
                  ) -> list[list[SafetyEvent]]:
    """Drives of 10 frames (0.15 s, shorter than stuck_after) with a turn of 10 frames
    between them; the stasis sensor sees progress only if `progress`. Events per drive."""
    per_drive: list[list[SafetyEvent]] = []
    frame = 0
    for _ in range(drives):
        events: list[SafetyEvent] = []
        for _ in range(10):
            frame += 1
            values = {**QUIET, 58: int(progress)}
            events += sup.on_frame(values, frame * DT, FORWARD).events
        for _ in range(10):
            frame += 1
            sup.on_frame({**QUIET, 58: 0}, frame * DT, WheelCommand(100, -100))
        per_drive.append(events)
    return per_drive


def test_short_drives_without_progress_add_up_to_stuck() -> None:
    # Wedged where no switch closes, the boundary follower's drives each end before
    # stuck_after; the turns between them must not forgive the missing progress.
    per_drive = _short_drives(_supervisor(stuck_after=0.3, stuck_repeats=100), 6)
    kinds = [[e.kind for e in events] for events in per_drive]
    assert kinds[:2] == [[], []]  # 0.3 s of pushing only during the third drive
    assert all(k == [EventKind.STUCK] for k in kinds[2:])  # then every drive, at once
    assert not _short_drives(_supervisor(stuck_after=0.3), 6, progress=True)[-1]


def test_low_battery_ends_the_run_after_the_hold_time() -> None:
    sup = _supervisor(low_battery=0.1, battery_hold=1.0)
    low = {**QUIET, 25: 200, 26: 2696}
    assert battery_fraction(low) is not None
    assert not sup.on_frame(low, 0.0, FORWARD).end_run
    assert not sup.on_frame(low, 0.5, FORWARD).end_run
    verdict = sup.on_frame(low, 1.0, FORWARD)
    assert verdict.end_run and not verdict.motion_allowed
    assert verdict.events[0].kind is EventKind.LOW_BATTERY
    assert sup.end_reason is not None and "battery" in sup.end_reason


def test_battery_blip_does_not_end_the_run() -> None:
    sup = _supervisor(low_battery=0.1, battery_hold=1.0)
    sup.on_frame({**QUIET, 25: 100}, 0.0, FORWARD)
    sup.on_frame(QUIET, 0.5, FORWARD)
    assert not sup.on_frame({**QUIET, 25: 100}, 1.2, FORWARD).end_run


def _push(sup: SafetySupervisor, start: float, seconds: float) -> list[SafetyEvent]:
    """Drive forward with the stasis wheel still for `seconds`, then turn for a second."""
    events: list[SafetyEvent] = []
    frames = int(seconds / DT)
    for i in range(frames):
        events += sup.on_frame({**QUIET, 58: 0}, start + i * DT, FORWARD).events
    for i in range(int(1.0 / DT)):
        events += sup.on_frame(QUIET, start + seconds + i * DT, WheelCommand(100, -100)).events
    return events


def test_a_robot_stuck_again_and_again_is_wedged_and_the_run_ends() -> None:
    sup = _supervisor()
    repeats = SafetyParams().stuck_repeats
    events: list[SafetyEvent] = []
    t = 0.0
    for _ in range(repeats - 1):  # stuck after stuck: each reported, the run goes on
        events += _push(sup, t, 0.5)
        t += 2.0
    assert [e.kind for e in events] == [EventKind.STUCK] * (repeats - 1)
    assert not any(e.fatal for e in events) and sup.end_reason is None
    events = _push(sup, t, 0.5)
    assert events[-1].fatal and "wedged" in events[-1].detail
    assert sup.end_reason is not None and sup.end_reason.startswith("stuck")
    assert sup.permit(FORWARD).is_stop


def test_stucks_far_apart_never_end_the_run() -> None:
    sup = _supervisor()
    for k in range(30):  # one a minute and a half: a healthy run bumping now and then
        _push(sup, k * 90.0, 0.5)
    assert sup.end_reason is None
