"""Pose re-synchronisation after a gap in the stream: a reconnect, or a restart after a kill.

`ResyncPilot` is the runner's Pilot with three additions:
- after `resync()` (the link was re-established) the next frame re-initialises the
  odometry baseline, so the pose does not jump whatever the encoders did meanwhile;
  the motion during the gap is integrated as one arc from the last counts to the new ones
  when that is plausible (each wheel at most MAX_WHEEL_SPEED for the gap's duration),
  which is exact for a robot that kept driving its last command;
- started with a checkpoint's PoseMark (a restart), the first frame anchors the planner
  frame at the mark's pose plus that arc, and the interrupted Advance is shortened by the
  distance already driven (its Bumped.travelled counts it again);
- every frame's pose and encoder counts go to a mark sink (the CheckpointStore);
- frames pass a FrameGuard first (daemon/frame_guard.py): an impossible frame counts as
  lost, a frame showing a new hazard stops the wheels and waits for the next to confirm.
"""

from __future__ import annotations

import math
from typing import Protocol

from btheta_daemon.coverage.actions import Action, Advance, Bumped
from btheta_daemon.daemon.checkpoint import PoseMark
from btheta_daemon.daemon.frame_guard import FrameGuard, Verdict
from btheta_daemon.daemon.pilot import Pilot, Tick
from btheta_daemon.daemon.primitives import MAX_WHEEL_MM_S, STOP, MotionParams
from btheta_daemon.daemon.safety import SafetySupervisor
from btheta_daemon.oi.odometry import Odometry
from btheta_daemon.oi.packets import RobotModel
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.pose import Pose, wrap_angle

# The OI's wheel speed limit (spec p. 13), m/s; plus slack for clock and frame jitter, m.
MAX_WHEEL_SPEED = MAX_WHEEL_MM_S / 1000.0
GAP_SLACK = 0.05
_ENC_LEFT, _ENC_RIGHT = 43, 44


class MarkSink(Protocol):
    def on_frame(self, mark: PoseMark) -> None: ...


def arc_between(model: RobotModel, start: Pose, before: tuple[int, int],
                after: tuple[int, int]) -> Pose:
    """The pose reached from start when the encoders went from `before` to `after` along
    one arc (constant wheel speeds): the odometry's own integration of one step."""
    odometry = Odometry(model, initial=start)
    odometry.update(SensorFrame({_ENC_LEFT: before[0], _ENC_RIGHT: before[1]}))
    return odometry.update(SensorFrame({_ENC_LEFT: after[0], _ENC_RIGHT: after[1]}))


def plausible(start: Pose, end: Pose, seconds: float, wheel_base: float) -> bool:
    """Whether a robot could have driven from start to end in `seconds`."""
    reach = MAX_WHEEL_SPEED * max(seconds, 0.0) + GAP_SLACK
    turn = abs(wrap_angle(end.theta - start.theta)) * wheel_base / 2.0
    return math.hypot(end.x - start.x, end.y - start.y) <= reach and turn <= reach


class ResyncPilot(Pilot):
    """Pilot that re-anchors odometry after a gap and reports pose marks."""

    def __init__(self, model: RobotModel, motion: MotionParams, safety: SafetySupervisor,
                 heading: float = 0.0, *, marks: MarkSink | None = None,
                 resume: PoseMark | None = None, resume_start: Pose | None = None) -> None:
        super().__init__(model, motion, safety, heading)
        self._wheel_base = motion.wheel_base
        self._marks = marks
        self._gap: PoseMark | None = resume
        self._last: PoseMark | None = None
        # The last frame's pose, frame and time, made into `_last` only when asked for
        # (a PoseMark per frame costs more than the rest of the frame's bookkeeping).
        self._unmarked: tuple[Pose, SensorFrame, float] | None = None
        # A restart: the interrupted action (the planner's first) began at resume_start.
        self._resume_start = resume_start
        self._first_pending = resume_start is not None
        self._deferred: Action | None = None
        self._already = 0.0  # of the interrupted Advance, driven before the restart
        self.guard = FrameGuard(model)
        self._command = STOP
        self.resyncs = 0
        self.gap_motion: list[float] = []  # metres integrated across each gap

    @property
    def last_mark(self) -> PoseMark | None:
        return self._mark()

    def _mark(self) -> PoseMark | None:
        if self._unmarked is not None:
            pose, frame, now = self._unmarked
            self._unmarked = None
            self._last = PoseMark(pose, _counts(frame), now)
        return self._last

    def resync(self) -> None:
        """The link is back: the next frame re-initialises the odometry baseline."""
        last = self._mark()
        self._gap = last if last is not None else PoseMark(self.pose, None, 0.0)
        self.motion.hold()

    def begin(self, action: Action) -> None:
        if self._first_pending:
            self._first_pending = False
            if self._gap is not None:
                # The interrupted action: wait for the first frame to know where the
                # robot is now.
                self._deferred = action
                return
            action = self._adapt(action, self.pose)
        super().begin(action)

    def on_frame(self, frame: SensorFrame, now: float) -> Tick:
        verdict = self.guard.check(frame.values, now, self._command)
        if verdict is Verdict.REBASE:
            self.resync()  # the counters jumped for real: re-anchor without a jump
        elif verdict is not Verdict.OK:
            # Rejected: as if the frame had been lost, the wheels keep the last command.
            # Suspect (a new hazard): wheels 0 now, act on it if the next frame agrees.
            if verdict is Verdict.SUSPECT:
                self._hold()
                self._command = STOP
            return Tick(self.pose, self._command, None, (), False, False)
        if self._gap is not None:
            self._rebase(frame, self._gap, now)
            self._gap = None
        if self._deferred is not None:
            action, self._deferred = self._deferred, None
            self.motion.begin(self._adapt(action, self.pose), self.pose)
        tick = super().on_frame(frame, now)
        tick = self._count_already(tick)
        self._command = tick.command
        self._unmarked = (tick.pose, frame, now)
        if self._marks is not None:
            mark = self._mark()
            assert mark is not None
            self._marks.on_frame(mark)
        return tick

    def _rebase(self, frame: SensorFrame, mark: PoseMark, now: float) -> None:
        pose = mark.pose
        counts = _counts(frame)
        if mark.encoders is not None and counts is not None:
            moved = arc_between(self.model, mark.pose, mark.encoders, counts)
            if plausible(mark.pose, moved, now - mark.t, self._wheel_base):
                pose = moved
        self.gap_motion.append(math.hypot(pose.x - mark.pose.x, pose.y - mark.pose.y))
        self.resyncs += 1
        self.guard.reset()
        # A fresh odometry whose frame has its origin at `pose` and its x axis along
        # pose.theta: the next update returns the origin, i.e. exactly `pose`.
        self.odometry = Odometry(self.model, turn_scale=self.odometry.turn_scale)
        self._heading = pose.theta
        self._cos, self._sin = math.cos(pose.theta), math.sin(pose.theta)
        self._dx, self._dy = pose.x, pose.y
        self.pose = pose

    def _adapt(self, action: Action, pose: Pose) -> Action:
        """The interrupted Advance, less what the robot drove of it before the restart
        (Rotate and FollowPath aim at absolute headings and points: run them again)."""
        start, self._resume_start = self._resume_start, None
        if start is None or not isinstance(action, Advance):
            return action
        ux, uy = math.cos(start.theta), math.sin(start.theta)
        along = (pose.x - start.x) * ux + (pose.y - start.y) * uy
        self._already = max(0.0, min(action.distance, along))
        return Advance(action.distance - self._already, action.kind)

    def _count_already(self, tick: Tick) -> Tick:
        obs = tick.observation
        if obs is None or not self._already:
            return tick
        already, self._already = self._already, 0.0
        if isinstance(obs, Bumped):
            obs = Bumped(obs.pose, obs.side, obs.travelled + already)
        return tick._replace(observation=obs)


def _counts(frame: SensorFrame) -> tuple[int, int] | None:
    left, right = frame.values.get(_ENC_LEFT), frame.values.get(_ENC_RIGHT)
    if left is None or right is None:
        return None
    return (left, right)
