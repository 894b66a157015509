"""`btheta replay --check`: the logged sensor frames, fed back through the daemon's own core,
must make it send every logged command again, byte for byte.

The inputs of a run are the sensor frames (with the time each was handled) and the moments
the planner's answers were applied (the planner thinks in a worker thread, so in a live run
its answer lands some frames after the observation it answers). Everything else follows:
the Pilot (odometry, safety supervisor, motion controller) turns each frame into the Drive
Direct the runner sends, the planner (same config, same seed) turns each observation into
the next action. The moment an action was applied is the action record's `frame` field
(the pilot's `frames` count at `begin`; a frame its guard rejects is not counted, and
does not move the motion on either) when the runner logs it, else its place among the
/oi/sensors records (exact in a lockstep simulation, where nothing runs between handling a
frame and logging it). Pause and resume (the control socket) and the shutdown's cancelling
of the motion are inputs too: applied at their logged frame (/btheta/control).

The runner's per-frame glue around the Pilot (send the tick's command; re-send Safe when the
OI reports Passive, at most every SAFE_RETRY; the opening, reconnect and shutdown commands)
is mirrored here in `_Replay`; the watchdog's between-frame link check is applied where
the log says it found a silent or lost link.
"""

from __future__ import annotations

import base64
import json
import re
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

from btheta_daemon.coverage.actions import Action, Finished, Observation
from btheta_daemon.coverage.errors import PlanningError
from btheta_daemon.daemon.checkpoint import CheckpointError
from btheta_daemon.daemon.log_extras import SOURCE_KEY, source_digest
from btheta_daemon.daemon.mcap_log import LogEntry
from btheta_daemon.daemon.recorder import describe_action, describe_observation
from btheta_daemon.daemon.runner import SAFE_RETRY
from btheta_daemon.oi.command_decoder import decode_commands
from btheta_daemon.oi.commands import Command, DriveDirect, Safe, Start, Stream, describe, encode
from btheta_daemon.oi.packets import RobotModel
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.replay.core import (
    RunSetup,
    build_pilot,
    build_planner,
    logged_stream_ids,
    run_setup,
)
from btheta_daemon.replay.errors import ReplayError
from btheta_daemon.replay.source import RunLog

TOPIC_SENSORS = "/oi/sensors"
TOPIC_COMMANDS = "/oi/commands"
TOPIC_ACTIONS = "/btheta/actions"
TOPIC_OBSERVATIONS = "/btheta/observations"
TOPIC_LOG = "/log"
# Pause / resume (control socket) and stop (shutdown), if logged: {"command", "frame"}.
TOPIC_CONTROL = "/btheta/control"
# The watchdog's Drive Direct 0 0 after a silent link (runner._try_stop_wheels) is the one
# command no frame explains; it follows a logged "link_silent" safety line.
LINK_SILENT = "link_silent"
LINK_LOST = "link_lost"
# The watchdog sends its stop right after logging the silence, well within a frame period
# (the next frame's command comes at least one 15 ms tick later).
WATCHDOG_STOP_WITHIN = 0.005
# daemon/reconnect.py notes this when a lost link is re-established (after its commands).
LINK_BACK = "robot link back after"
# A run restarted from a checkpoint (daemon/sim_restart.py, a systemd restart) is named so.
RESTARTED = re.compile(r"-restart\d+$")
# Record fields the runner adds around describe_action / describe_observation.
_BOOKKEEPING = ("index", "frame")


@dataclass(frozen=True)
class Sent:
    """One command: when it was sent, its bytes, and what they mean."""

    t: float
    data: bytes
    meaning: str

    def text(self) -> str:
        return f"{self.data.hex(' ')} ({self.meaning})"


@dataclass(frozen=True)
class Divergence:
    """The first place where the replay and the log disagree."""

    t: float
    what: str  # "command 1234", "action 17", "observation 17"
    expected: str  # what the log holds
    got: str  # what the replay produced

    def line(self) -> str:
        return (f"first divergence at t={self.t:.3f} s, {self.what}: expected {self.expected}, "
                f"got {self.got}")


@dataclass(frozen=True)
class CheckResult:
    """How much was compared, what the replayed planner cost, and the first divergence."""

    commands: int
    frames: int
    actions: int
    planner_time: float  # wall seconds the replayed planner took
    divergence: Divergence | None
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.divergence is None


def _sent(entry: LogEntry, model: RobotModel) -> Sent:
    obj = entry.obj
    try:
        data = base64.b64decode(obj["data"], validate=True)
    except (KeyError, TypeError, ValueError) as exc:
        raise ReplayError(f"/oi/commands message at t={entry.t:.3f} s has no valid 'data' "
                          f"bytes") from exc
    # What the bytes themselves say (an edited log's 'meaning' may tell of other bytes).
    commands = decode_commands(data, model)
    meaning = "; ".join(describe(c) for c in commands) or f"undecodable: {obj.get('meaning')}"
    return Sent(entry.t, data, meaning)


def _plain(record: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in record.items() if k not in _BOOKKEEPING}


def _same(ours: dict[str, object], logged: dict[str, Any]) -> bool:
    # Tuples become lists in JSON; compare the JSON forms.
    same: bool = json.loads(json.dumps(ours)) == _plain(logged)
    return same


class _Replay:
    """Walks a log's messages in order, driving the pilot and the planner, and compares."""

    def __init__(self, setup: RunSetup) -> None:
        self.setup = setup
        self.model = setup.config.robot.model
        self.pilot = build_pilot(setup)
        self.planner = build_planner(setup)
        self.logged: deque[Sent] = deque()
        self.ours: deque[Sent] = deque()
        self.compared = 0
        self.frames = 0
        self.divergence: Divergence | None = None
        self.notes: list[str] = []
        self.planner_time = 0.0
        # (frames before it, counted by the pilot?, record) of each action / control record
        self.begins: deque[tuple[int, bool, LogEntry]] = deque()
        self.next_action: Action | None = None
        self.next_index = 1
        self.executing = False
        self.observed: deque[tuple[float, Observation]] = deque()
        self.logged_obs: deque[LogEntry] = deque()
        self.silent_at: float | None = None  # when the watchdog last reported silence
        self.stop_bytes = encode(DriveDirect(0, 0), self.model)
        self.safe_sent = -SAFE_RETRY
        self.started = False
        self.planner_error: str | None = None
        self._think(self.planner.first_action)

    # --- what the replay produces ---------------------------------------------------
    def _send(self, t: float, cmd: Command) -> None:
        self.ours.append(Sent(t, encode(cmd, self.model), describe(cmd)))

    def _think(self, fn: Any, *args: Any) -> None:
        start = time.perf_counter()
        try:
            action = fn(*args)
        except PlanningError as exc:  # the live run's planner task died the same way?
            self.planner_error = str(exc)
            action = Finished()
        except CheckpointError as exc:  # the journal a restarted run resumed from
            self._diverge(0.0, "the resumed checkpoint's journal", "the journalled actions",
                          str(exc))
            action = Finished()
        finally:
            self.planner_time += time.perf_counter() - start
        self.next_action = None if isinstance(action, Finished) else action

    def _open(self, t: float) -> None:
        self.started = True
        self._send(t, Start())
        self._send(t, Safe())
        self._send(t, Stream(logged_stream_ids(self.setup)))
        self.pilot.safety.start_link(t)

    def _begin_due(self) -> None:
        while self.begins and self.divergence is None:
            due, by_pilot, record = self.begins[0]
            if due > (self.pilot.frames if by_pilot else self.frames):
                return
            self.begins.popleft()
            if record.topic == TOPIC_CONTROL:
                self._control(record)
                continue
            index = record.obj.get("index", self.next_index)
            if self.next_action is None or self.executing:
                self._diverge(record.t, f"action {index}",
                              f"{_plain(record.obj)} applied after frame {self.frames}",
                              "the replayed motion still running" if self.executing
                              else self._no_action())
                return
            ours = describe_action(self.next_action)
            if not _same(ours, record.obj):
                self._diverge(record.t, f"action {index}", str(_plain(record.obj)), str(ours))
                return
            self.pilot.begin(self.next_action)
            self.next_action = None
            self.next_index += 1
            self.executing = True

    def _control(self, record: LogEntry) -> None:
        command = record.obj.get("command")
        if command in ("pause", "resume"):
            self.pilot.paused = command == "pause"  # as Daemon.pause() / resume() do
        elif command == "stop":  # the runner's shutdown drops the action in progress
            self.pilot.motion.cancel()
            self.executing = False

    def _no_action(self) -> str:
        if self.planner_error is not None:
            return f"no action (the replayed planner failed: {self.planner_error})"
        return "no action (the replayed planner had finished)"

    def on_frame(self, entry: LogEntry) -> None:
        if not self.started:
            self._open(entry.t)
        self._begin_due()
        try:
            packets = entry.obj["packets"]
            frame = SensorFrame({int(k): int(v) for k, v in packets.items()}, self.model)
            # The exact clock reading when logged: a ns-rounded time can flip a timer's
            # comparison (0.3 s of stasis is exactly 20 ticks of 15 ms).
            t = float(entry.obj.get("clock", entry.t))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ReplayError(f"malformed /oi/sensors message at t={entry.t:.3f} s") from exc
        tick = self.pilot.on_frame(frame, t)
        self.frames += 1
        self._send(t, DriveDirect(tick.command.right, tick.command.left))
        if tick.observation is not None and self.executing:
            self.executing = False
            self.observed.append((t, tick.observation))
            self._think(self.planner.step, tick.observation)
        if tick.passive and not tick.end_run and t - self.safe_sent > SAFE_RETRY:
            self.safe_sent = t
            self._send(t, Safe())
        # No link check of our own here: when the live watchdog ran depends on how the
        # event loop interleaved it with the reader (a read can carry several frames,
        # and a frame the guard rejects does not count as one), and a check that finds
        # nothing changes nothing. What it found is logged (LINK_SILENT / LINK_LOST) and
        # applied at that time in on_entry.
        self.silent_at = None
        self._compare()

    def _reconnected(self, t: float) -> None:
        """The Reconnector got the link back: Start, Safe, Stream, then the pilot resyncs."""
        if not self.started:
            return
        self._send(t, Start())
        self._send(t, Safe())
        self._send(t, Stream(logged_stream_ids(self.setup)))
        self.pilot.resync()
        self._compare()

    def shutdown(self, t: float) -> None:
        """The runner's clean end: wheels 0, stream off, Start (Passive)."""
        for cmd in (DriveDirect(0, 0), Stream(()), Start()):
            self._send(t, cmd)

    # --- what the log holds ----------------------------------------------------------
    def on_entry(self, entry: LogEntry) -> None:
        topic = entry.topic
        if topic == TOPIC_SENSORS:
            self.on_frame(entry)
        elif topic == TOPIC_COMMANDS:
            if not self.started and not self.logged:
                self._open(entry.t)
            sent = _sent(entry, self.model)
            if (self.silent_at is not None and not self.ours and sent.data == self.stop_bytes
                    and sent.t - self.silent_at < WATCHDOG_STOP_WITHIN):
                self.silent_at = None  # the watchdog's one stop after a silent link
                self.compared += 1
                return
            self.logged.append(sent)
            self._compare()
        elif ((topic == TOPIC_ACTIONS and entry.obj.get("action") != "finished")
              or topic == TOPIC_CONTROL):
            frame = entry.obj.get("frame")
            if frame is None:
                self.begins.append((self.frames, False, entry))
            else:
                self.begins.append((int(frame), True, entry))
        elif topic == TOPIC_OBSERVATIONS:
            self.logged_obs.append(entry)
            self._compare_observations()
        elif topic == TOPIC_LOG:
            message = str(entry.obj.get("message", ""))
            if LINK_SILENT in message or LINK_LOST in message:
                # The watchdog noticed the silence at this time: the same check here puts
                # the supervisor (and the pilot's hold) in the state the live one was in.
                self.pilot.check_link(entry.t)
                self.silent_at = entry.t
            elif message.startswith(LINK_BACK):
                self._reconnected(entry.t)

    def _compare(self) -> None:
        while self.logged and self.ours and self.divergence is None:
            logged = self.logged.popleft()
            ours = self.ours.popleft()
            self.compared += 1
            if logged.data != ours.data:
                self._diverge(logged.t, f"command {self.compared}", logged.text(), ours.text())

    def _compare_observations(self) -> None:
        while self.observed and self.logged_obs and self.divergence is None:
            (t, obs), record = self.observed.popleft(), self.logged_obs.popleft()
            ours = describe_observation(obs)
            if not _same(ours, record.obj):
                self._diverge(t, f"observation {record.obj.get('index', '?')}",
                              str(_plain(record.obj)), str(ours))

    def _diverge(self, t: float, what: str, expected: str, got: str) -> None:
        if self.divergence is None:
            self.divergence = Divergence(t, what, expected, got)

    def finish(self, complete: bool) -> None:
        """End of the log: a closed log also holds the shutdown; leftovers disagree."""
        if complete and self.started:
            self.shutdown(self.logged[-1].t if self.logged else 0.0)
        self._compare()
        if self.divergence is not None:
            return
        if self.planner_error is not None:
            self.notes.append(f"the replayed planner failed where the run's did: "
                              f"{self.planner_error}")
        if self.logged and not complete:
            # A chunk can end between a frame's command and its sensor record.
            self.notes.append(f"the log is cut off after frame {self.frames}, "
                              f"{len(self.logged)} command(s) later: compared up to there")
        elif self.logged:
            extra = self.logged[0]
            self._diverge(extra.t, f"command {self.compared + 1}", extra.text(),
                          "nothing (the replay sends no further command)")
        elif self.ours and complete:
            missing = self.ours[0]
            self.notes.append(f"the log ends before the replay's {missing.text()} "
                              f"(the link was gone at shutdown?)")
        elif not complete:
            self.notes.append(f"the log is cut off after frame {self.frames}: compared up "
                              f"to there")


def check_run(log: RunLog) -> CheckResult:
    """Replay one run's log through the core its metadata describes; stop at a divergence."""
    setup = run_setup(log.metadata)
    replay = _Replay(setup)
    logged_source = log.metadata.get(SOURCE_KEY)
    if logged_source is not None and logged_source != source_digest():
        replay.notes.append(f"other btheta code wrote this log (source {logged_source}, "
                            f"installed {source_digest()}): a divergence may come from the "
                            f"change of code, not from the run")
    for entry in log:
        replay.on_entry(entry)
        if replay.divergence is not None:
            break
    replay.finish(log.complete and not log.truncated)
    if setup.resume is not None:
        replay.notes.append(f"this run went on from a killed run's checkpoint: its planner "
                            f"replayed {len(setup.resume.journal)} journalled steps first")
    elif RESTARTED.search(log.metadata.get("run_id", "")):
        replay.notes.append("this run went on from a killed run's checkpoint, which its "
                            "log does not hold (written before logs carried it): expect a "
                            "divergence at its first action")
    return CheckResult(commands=replay.compared, frames=replay.frames,
                       actions=replay.next_index - 1, planner_time=replay.planner_time,
                       divergence=replay.divergence, notes=tuple(replay.notes))
