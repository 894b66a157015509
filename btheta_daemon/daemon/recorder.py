"""What a run writes to its MCAP log, and the true trajectory a simulation keeps for judging.

The runner calls `frame()` once per stream frame (sensors, odometry pose, ground truth),
`command()` for every byte string sent to the robot, `action()` / `observation()` for each
planner exchange, and `model()` now and then. With no McapLog it only keeps the trajectory.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from btheta_daemon.coverage.actions import (
    Action,
    Advance,
    Bumped,
    Completed,
    Finished,
    FollowPath,
    Observation,
    Rotate,
)
from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.daemon.safety import SafetyEvent
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.pose import Pose

Cell = tuple[int, int]


def describe_action(action: Action) -> dict[str, object]:
    """A JSON-able record of an action for the log."""
    if isinstance(action, Rotate):
        return {"action": "rotate", "heading": action.heading, "kind": action.kind}
    if isinstance(action, Advance):
        return {"action": "advance", "distance": action.distance, "kind": action.kind}
    if isinstance(action, FollowPath):
        return {"action": "follow_path", "points": [list(p) for p in action.points],
                "kind": action.kind}
    if isinstance(action, Finished):
        return {"action": "finished"}
    raise TypeError(f"not an action: {action!r}")


def describe_observation(obs: Observation) -> dict[str, object]:
    pose = {"x": obs.pose.x, "y": obs.pose.y, "theta": obs.pose.theta}
    if isinstance(obs, Completed):
        return {"observation": "completed", "pose": pose}
    if isinstance(obs, Bumped):
        return {"observation": "bumped", "pose": pose, "side": obs.side,
                "travelled": obs.travelled}
    raise TypeError(f"not an observation: {obs!r}")


class Recorder:
    """Writes the run to an McapLog (if any) and keeps the simulated robot's true path."""

    def __init__(self, log: McapLog | None, truth: Callable[[], Pose] | None,
                 origin: Pose | None = None) -> None:
        self.log = log
        self._truth = truth
        self.trajectory: list[tuple[float, float]] = []
        self.odometry: list[tuple[float, float]] = []
        # Where the planner frame ("odom") sits in the map (a simulation's start): logged on
        # /tf with the first frame, so Foxglove draws /pose and /sim/ground_truth together.
        self.origin = origin
        self._tf_logged = False
        self._kind: str | None = None
        if truth is not None:
            start = truth()
            self.trajectory.append((start.x, start.y))

    def frame(self, t: float, frame: SensorFrame, pose: Pose) -> None:
        self.odometry.append((pose.x, pose.y))
        truth = self._truth() if self._truth is not None else None
        if truth is not None:
            self.trajectory.append((truth.x, truth.y))
        log = self.log
        if log is None:
            return
        if self.origin is not None and not self._tf_logged:
            self._tf_logged = True
            o = self.origin
            log.transform(t, "map", "odom", o.x, o.y, o.theta)
        log.frame(t, frame.values, (pose.x, pose.y, pose.theta),
                  None if truth is None else (truth.x, truth.y, truth.theta))

    def command(self, t: float, data: bytes, meaning: str) -> None:
        if self.log is not None:
            self.log.command(t, data, meaning)

    def action(self, t: float, action: Action, index: int, frame: int | None = None) -> None:
        """An action as the pilot begins it; `frame` = the pilot's frame count at that moment
        (what `btheta replay --check` needs to apply it at the same frame)."""
        if self.log is None:
            return
        record = describe_action(action)
        record["index"] = index
        if frame is not None:
            record["frame"] = frame
        self.log.raw("/btheta/actions", t, record)
        kind = getattr(action, "kind", "finished")
        if kind != self._kind:
            self._kind = kind
            self.log.mode(t, kind, {"action": index})
        if isinstance(action, FollowPath):
            self.log.paths(t, [(action.kind, list(action.points))])

    def observation(self, t: float, obs: Observation, index: int) -> None:
        if self.log is not None:
            record = describe_observation(obs)
            record["index"] = index
            self.log.raw("/btheta/observations", t, record)

    def events(self, t: float, events: Iterable[SafetyEvent]) -> None:
        if self.log is None:
            return
        for event in events:
            level = "error" if event.fatal else "warning"
            self.log.log(t, level, f"{event.kind.value}: {event.detail}", "safety")

    def control(self, t: float, command: str, frame: int) -> None:
        """Pause / resume / stop (the motion is cancelled at shutdown), with the pilot's frame
        count when it took effect (for replay)."""
        if self.log is not None:
            self.log.raw("/btheta/control", t, {"command": command, "frame": frame})

    def result(self, t: float, figures: dict[str, object]) -> None:
        """The run's end figures (reason, planner time, stream counters) on /btheta/result."""
        if self.log is not None:
            self.log.raw("/btheta/result", t, figures)

    def note(self, t: float, level: str, message: str, name: str = "runner") -> None:
        if self.log is not None:
            self.log.log(t, level, message, name)

    def model(self, t: float, covered: Iterable[Cell], blocked: Iterable[Cell],
              cell_size: float) -> None:
        """The planner's model M (covered cells, blocked cells) as a grid."""
        if self.log is None:
            return
        cov, blk = list(covered), list(blocked)
        cells = cov + blk
        if not cells:
            return
        xs = [c[0] for c in cells]
        ys = [c[1] for c in cells]
        x0, y0 = min(xs), min(ys)
        shape = (max(ys) - y0 + 1, max(xs) - x0 + 1)
        m = np.zeros(shape, dtype=np.uint8)
        b = np.zeros(shape, dtype=np.uint8)
        for cx, cy in cov:
            m[cy - y0, cx - x0] = 1
        for cx, cy in blk:
            b[cy - y0, cx - x0] = 1
        # Cell (i, j) is the square of side d centred on (i d, j d) (coverage/model_m.py).
        origin = ((x0 - 0.5) * cell_size, (y0 - 0.5) * cell_size)
        self.log.model(t, {"M": m, "blocked": b}, cell_size, origin)

    def maybe_flush(self, now: float) -> None:
        if self.log is not None:
            self.log.maybe_flush(now)
