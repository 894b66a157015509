"""How a run's faults read in its status, and which ended runs keep their checkpoint.

The status mode of a run is its planner mode ("boustrophedon", ...) unless something is
wrong: then one short phrase a user can act on ("fault: robot not answering"). A run
that ended on a fault keeps that phrase as the last run's mode.
"""

from __future__ import annotations

from collections.abc import Sequence

from btheta_daemon.daemon.safety import EventKind, SafetyEvent

NOT_ANSWERING = "fault: robot not answering"
# Safety event kinds (the prefix of a run's end reason) and the status they give.
_FAULTS: dict[str, str] = {
    EventKind.LINK_LOST.value: NOT_ANSWERING,
    EventKind.LOW_BATTERY.value: "fault: low battery (run state saved)",
    EventKind.WHEEL_DROP.value: "fault: wheel drop (robot lifted or fell)",
    EventKind.OVERCURRENT.value: "fault: wheel overcurrent (stuck wheel)",
    EventKind.CLIFF.value: "fault: cliff",
    EventKind.STUCK.value: "fault: stuck (no progress)",
}
# Checkpoint statuses of ended runs worth keeping: not resumed by a restart, but saved.
KEEP = {EventKind.LOW_BATTERY.value: "low battery", EventKind.LINK_LOST.value: "link lost",
        EventKind.STUCK.value: "stuck"}


def _kind(reason: str) -> str:
    return reason.partition(":")[0].strip()


def fault_mode(reason: str) -> str | None:
    """The status mode of a run that ended for `reason`; None if it was no fault."""
    return _FAULTS.get(_kind(reason))


def live_mode(kind: str, events: Sequence[SafetyEvent]) -> str:
    """The mode of a running run: NOT_ANSWERING while the stream is silent."""
    for event in reversed(events):
        if event.kind is EventKind.LINK_RESTORED:
            break
        if event.kind in (EventKind.LINK_SILENT, EventKind.LINK_LOST):
            return NOT_ANSWERING
    return kind


def checkpoint_status(reason: str, finished: bool) -> str | None:
    """None: the run's checkpoint can go (finished, or stopped on purpose); else the
    status to keep it under."""
    if finished:
        return None
    return KEEP.get(_kind(reason))
