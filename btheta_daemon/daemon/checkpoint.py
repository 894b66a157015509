"""Crash-safe checkpoints of a run in the state directory, so a killed daemon resumes it.

What is saved, and why this way (format version CHECKPOINT_VERSION):

- The planner (coverage/planner.py `BThetaPlanner`) keeps its progress in a generator
  (Algorithm 3 written as a coroutine), and a generator cannot be pickled. The planner is
  sans-IO and deterministic for its params and seed, so its whole state (models M and B,
  the boundary follower, the backtracking list) is a function of the observations it was
  fed. The checkpoint therefore journals every (action, observation) pair, one JSON line
  each, appended and fsynced after every planner step (`journal.jsonl`); a restart feeds
  them to a fresh planner, which rebuilds M and B and asks for the same next action.
  Every replayed action is compared with the journalled one: a planner that changed
  between the kill and the restart is refused (CheckpointError), never resumed wrong.
  Replaying costs the run's planner time so far (seconds). JSON, not pickle: a state file
  must not be able to run code.
- `state.json`: version, run id, seed, planner params, how many journal lines are valid,
  the pose mark when the pending action began, the status. Rewritten atomically (tmp
  file + fsync + os.replace + fsync of the directory) after every planner step, after the
  journal line it counts, so a torn journal line is never counted.
- `pose.json`: the latest odometry pose (planner frame) with the raw encoder counts and
  the time, rewritten every MARK_EVERY frames WITHOUT fsync: it survives the process
  being killed (the data is in the kernel's page cache), not a power cut (then the pose
  in state.json, at the last planner step, is used). A restart integrates the encoder
  counts from this mark to the robot's current counts (daemon/resync.py), which covers
  the motion after the last mark, including the robot driving on while no daemon ran.

A restarted run's log carries the checkpoint it resumed from (`resume_metadata`, the
"resume" entry of its metadata record, written at the head of every file of the log), so
`btheta replay --check` rebuilds the restarted daemon exactly: the journal replayed into
a fresh planner, the pilot started from the same pose marks.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import structlog

from btheta_daemon.coverage.actions import (
    Action,
    Bumped,
    Completed,
    Observation,
)
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.daemon.durable import fsync_directory
from btheta_daemon.daemon.errors import DaemonError
from btheta_daemon.daemon.recorder import describe_action, describe_observation
from btheta_daemon.pose import Pose

log = structlog.get_logger(__name__)

CHECKPOINT_VERSION = 1
STATE_FILE = "state.json"
JOURNAL_FILE = "journal.jsonl"
POSE_FILE = "pose.json"
# Pose marks every 4 frames (60 ms): the motion between the last mark and a kill is
# integrated as one arc on restart; 60 ms of it is a few millimetres at 0.2 m/s.
MARK_EVERY = 4
STATUS_RUNNING = "running"
# The log metadata key holding the checkpoint a restarted run resumed from (JSON).
RESUME_KEY = "resume"

Counts = tuple[int, int]


class CheckpointError(DaemonError):
    """A checkpoint in the state directory cannot be used (corrupt, other version, other
    planner); the message says which file and what to do."""


@dataclass(frozen=True, slots=True)
class PoseMark:
    """Where odometry put the robot (planner frame), the raw encoder counts (left, right;
    None on a Create 1) and the daemon clock's time of that frame."""

    pose: Pose
    encoders: Counts | None
    t: float

    def to_json(self) -> dict[str, object]:
        return {"x": self.pose.x, "y": self.pose.y, "theta": self.pose.theta,
                "encoders": list(self.encoders) if self.encoders is not None else None,
                "t": self.t}

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> PoseMark:
        enc = data.get("encoders")
        encoders = (int(enc[0]), int(enc[1])) if enc is not None else None
        return PoseMark(Pose(float(data["x"]), float(data["y"]), float(data["theta"])),
                        encoders, float(data["t"]))


@dataclass(frozen=True, slots=True)
class JournalEntry:
    action: dict[str, Any]
    observation: dict[str, Any]


@dataclass(frozen=True, slots=True)
class Checkpoint:
    """A run as the state directory holds it."""

    run_id: str
    seed: int
    params: PlannerParams
    journal: tuple[JournalEntry, ...]
    action_start: PoseMark  # when the pending (interrupted) action began
    mark: PoseMark  # the latest pose mark (pose.json, else action_start)
    status: str
    restarts: int

    @property
    def resumable(self) -> bool:
        return self.status == STATUS_RUNNING

    def to_json(self) -> dict[str, object]:
        """Everything a restart uses, as JSON (the journal in its file's form)."""
        return {"version": CHECKPOINT_VERSION, "run_id": self.run_id, "seed": self.seed,
                "params": dataclasses.asdict(self.params),
                "journal": [{"a": e.action, "o": e.observation} for e in self.journal],
                "action_start": self.action_start.to_json(), "mark": self.mark.to_json(),
                "status": self.status, "restarts": self.restarts}

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> Checkpoint:
        """The checkpoint `to_json` described; KeyError / TypeError / ValueError if not."""
        if data.get("version") != CHECKPOINT_VERSION:
            raise ValueError(f"checkpoint version {data.get('version')!r} is not "
                             f"{CHECKPOINT_VERSION}")
        return Checkpoint(
            run_id=str(data["run_id"]), seed=int(data["seed"]),
            params=PlannerParams(**data["params"]),
            journal=tuple(JournalEntry(e["a"], e["o"]) for e in data["journal"]),
            action_start=PoseMark.from_json(data["action_start"]),
            mark=PoseMark.from_json(data["mark"]), status=str(data["status"]),
            restarts=int(data["restarts"]))


def resume_metadata(checkpoint: Checkpoint | None) -> dict[str, str]:
    """The log metadata of a run that resumes from `checkpoint` (none for a fresh run)."""
    if checkpoint is None:
        return {}
    return {RESUME_KEY: json.dumps(checkpoint.to_json(), separators=(",", ":"))}


def resumed_from(metadata: Mapping[str, str]) -> Checkpoint | None:
    """The checkpoint a logged run resumed from (`resume_metadata`), None for a fresh run."""
    text = metadata.get(RESUME_KEY)
    if text is None:
        return None
    try:
        return Checkpoint.from_json(json.loads(text))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise CheckpointError(f"the log's '{RESUME_KEY}' metadata is not a checkpoint "
                              f"({exc!r})") from exc


def observation_from(record: Mapping[str, Any]) -> Observation:
    """The Observation a journal record (recorder.describe_observation) describes."""
    p = record["pose"]
    pose = Pose(float(p["x"]), float(p["y"]), float(p["theta"]))
    if record["observation"] == "completed":
        return Completed(pose)
    if record["observation"] == "bumped":
        return Bumped(pose, record["side"], float(record["travelled"]))
    raise ValueError(f"unknown observation {record['observation']!r}")


def _normal(record: Mapping[str, object]) -> Any:
    # Tuples become lists and floats stay exact through JSON: compare what a file holds.
    return json.loads(json.dumps(record))


def write_atomic(path: Path, data: bytes, durable: bool = True) -> None:
    """Replace path with data: tmp file (+ fsync), os.replace (+ fsync of the directory)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as stream:
        stream.write(data)
        if durable:
            stream.flush()
            os.fsync(stream.fileno())
    os.replace(tmp, path)
    if durable:
        fsync_directory(path.parent)


class CheckpointStore:
    """The checkpoint files of the one run a state directory holds."""

    def __init__(self, directory: Path, durable: bool = True) -> None:
        self.directory = directory
        self.durable = durable
        self._journal: Any = None
        self._state: dict[str, Any] = {}
        self._frames = 0
        self.latest: PoseMark | None = None

    # --- writing ------------------------------------------------------------------
    def start(self, run_id: str, seed: int, params: PlannerParams, mark: PoseMark,
              restarts: int = 0, journal: tuple[JournalEntry, ...] = ()) -> None:
        """A new run (or a resumed one, journal kept): files written, journal open."""
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            with open(self.directory / JOURNAL_FILE, "w", encoding="utf-8") as stream:
                for entry in journal:
                    stream.write(json.dumps({"a": entry.action, "o": entry.observation}) + "\n")
                stream.flush()
                if self.durable:
                    os.fsync(stream.fileno())
            self._journal = open(self.directory / JOURNAL_FILE, "a", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise CheckpointError(f"cannot write checkpoints in {self.directory}: "
                                  f"{exc.strerror}; check paths.state_dir") from exc
        self.latest = mark
        self._state = {"version": CHECKPOINT_VERSION, "run_id": run_id, "seed": seed,
                       "params": dataclasses.asdict(params), "steps": len(journal),
                       "action_start": mark.to_json(), "status": STATUS_RUNNING,
                       "restarts": restarts}
        self._write_state()

    def on_frame(self, mark: PoseMark) -> None:
        """Every frame: keep the mark; every MARK_EVERY frames put it in pose.json."""
        self.latest = mark
        self._frames += 1
        if self._frames % MARK_EVERY == 0 and self._state:
            try:
                write_atomic(self.directory / POSE_FILE,
                             json.dumps(mark.to_json()).encode(), durable=False)
            except OSError as exc:
                log.warning("pose mark not written", error=str(exc))

    def step(self, action: Action, observation: Observation) -> None:
        """The planner got `observation` for `action`: journal it (fsync), then the state."""
        if self._journal is None:
            return
        line = json.dumps({"a": _normal(describe_action(action)),
                           "o": _normal(describe_observation(observation))})
        self._journal.write(line + "\n")
        self._journal.flush()
        if self.durable:
            os.fsync(self._journal.fileno())
        self._state["steps"] += 1
        if self.latest is not None:
            self._state["action_start"] = self.latest.to_json()
        self._write_state()

    def end(self, status: str | None) -> None:
        """The run ended: None removes the checkpoint (finished or stopped on purpose);
        a status (e.g. "low battery") keeps it, marked so a restart does not resume it."""
        if self._journal is not None:
            self._journal.close()
            self._journal = None
        if status is None:
            self.clear()
        elif self._state:
            self._state["status"] = status
            self._write_state()

    def clear(self) -> None:
        for name in (STATE_FILE, JOURNAL_FILE, POSE_FILE):
            with contextlib.suppress(FileNotFoundError):
                (self.directory / name).unlink()

    def _write_state(self) -> None:
        write_atomic(self.directory / STATE_FILE,
                     json.dumps(self._state, indent=1).encode(), self.durable)

    # --- reading ------------------------------------------------------------------
    def load(self) -> Checkpoint | None:
        """The checkpoint in the directory, None if there is none."""
        path = self.directory / STATE_FILE
        try:
            state = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            raise CheckpointError(f"{path}: unreadable checkpoint ({exc}); "
                                  f"remove {self.directory} to start afresh") from exc
        if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
            raise CheckpointError(f"{path}: checkpoint version "
                                  f"{state.get('version') if isinstance(state, dict) else '?'}"
                                  f" is not {CHECKPOINT_VERSION}; remove it to start afresh")
        try:
            journal = self._read_journal(int(state["steps"]))
            start = PoseMark.from_json(state["action_start"])
            return Checkpoint(
                run_id=str(state["run_id"]), seed=int(state["seed"]),
                params=PlannerParams(**state["params"]), journal=journal,
                action_start=start, mark=self._read_mark(start),
                status=str(state["status"]), restarts=int(state.get("restarts", 0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{path}: malformed checkpoint ({exc!r}); "
                                  f"remove {self.directory} to start afresh") from exc

    def _read_journal(self, steps: int) -> tuple[JournalEntry, ...]:
        path = self.directory / JOURNAL_FILE
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except OSError as exc:
            raise CheckpointError(f"{path}: cannot read the journal: {exc.strerror}") from exc
        if len(lines) < steps:
            raise CheckpointError(f"{path}: {len(lines)} journal lines, state counts {steps}")
        entries = []
        for line in lines[:steps]:  # anything after them was never counted: torn or late
            data = json.loads(line)
            entries.append(JournalEntry(data["a"], data["o"]))
        return tuple(entries)

    def _read_mark(self, start: PoseMark) -> PoseMark:
        try:
            mark = PoseMark.from_json(json.loads((self.directory / POSE_FILE).read_text()))
        except (OSError, ValueError, KeyError, TypeError):
            return start
        return mark if mark.t >= start.t else start


class CheckpointedPlanner(BThetaPlanner):
    """A BThetaPlanner that journals each step in a CheckpointStore (if any: replay keeps
    none) and, given a checkpoint, first replays its journal (first_action() returns the
    interrupted action)."""

    def __init__(self, params: PlannerParams, seed: int, store: CheckpointStore | None,
                 resume: Checkpoint | None = None) -> None:
        super().__init__(params, seed)
        self.store = store
        self.resume = resume
        self.pending: Action | None = None
        self.replayed = 0

    def first_action(self) -> Action:
        action = super().first_action()
        if self.resume is not None:
            for entry in self.resume.journal:
                if _normal(describe_action(action)) != entry.action:
                    raise CheckpointError(
                        f"checkpoint of {self.resume.run_id}: replayed step "
                        f"{self.replayed + 1} gave {describe_action(action)}, the journal "
                        f"says {entry.action}; the planner changed: remove the checkpoint")
                action = super().step(observation_from(entry.observation))
                self.replayed += 1
        self.pending = action
        return action

    def step(self, observation: Observation) -> Action:
        if self.pending is not None and self.store is not None:
            self.store.step(self.pending, observation)
        action = super().step(observation)
        self.pending = action
        return action


def checkpoint_for_run(state_dir: Path) -> tuple[CheckpointStore | None, Checkpoint | None]:
    """The store for the next run in state_dir and the killed run to resume (if any).

    A state directory that is missing (systemd's StateDirectory= makes it) or cannot be
    written gives no store (the run goes on without checkpoints, a warning logged); an
    unusable checkpoint is logged and set aside (renamed `state.json.bad`) so that one bad
    file cannot stop every future run.
    """
    store = CheckpointStore(state_dir)
    if not state_dir.is_dir():
        log.warning("no checkpoints: state directory missing", path=str(state_dir))
        return None, None
    try:
        probe = state_dir / ".writable"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        log.warning("no checkpoints: state directory not writable", path=str(state_dir),
                    error=exc.strerror)
        return None, None
    try:
        checkpoint = store.load()
    except CheckpointError as exc:
        log.error("checkpoint set aside", error=str(exc))
        with contextlib.suppress(OSError):
            os.replace(state_dir / STATE_FILE, state_dir / (STATE_FILE + ".bad"))
        return store, None
    if checkpoint is not None and not checkpoint.resumable:
        log.info("last run's state kept, not resumed", run_id=checkpoint.run_id,
                 status=checkpoint.status)
        return store, None
    return store, checkpoint


def has_resumable(state_dir: Path) -> bool:
    """Whether state_dir holds a killed run to resume at once (as after a systemd restart)."""
    try:
        checkpoint = CheckpointStore(state_dir).load()
    except CheckpointError:
        return False
    return checkpoint is not None and checkpoint.resumable
