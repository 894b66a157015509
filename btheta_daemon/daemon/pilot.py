"""The per-frame brain, sans-IO: odometry, safety, motion; one SensorFrame in, one command out.

The runner calls `on_frame(frame, now)` for every stream frame (every 15 ms) and sends the
returned command at once. Poses are in the planner frame: the odometry frame rotated so its
axes match the frame the planner should use (for a simulation: the map's, so that the
boustrophedon lanes run along the map's walls as in the ideal-executor bench), with the
origin at the start position. When the motion controller knows better than odometry where
the robot is (wheels spinning against a wall), the correction shifts that frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

from btheta_daemon.coverage.actions import Action, Observation
from btheta_daemon.daemon.motion import Contact, MotionController
from btheta_daemon.daemon.primitives import STOP, MotionParams, WheelCommand
from btheta_daemon.daemon.safety import EventKind, SafetyEvent, SafetySupervisor, Verdict
from btheta_daemon.oi.odometry import Odometry
from btheta_daemon.oi.packets import RobotModel
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.pose import Pose, wrap_angle

# Packet 35 values (spec p. 29): 0 off, 1 passive, 2 safe, 3 full.
OI_MODE_PASSIVE = 1
OI_MODE_SAFE = 2
# Packet 7 bits 0/1: bump right / left (spec p. 23); packets 9-12 cliffs (p. 24).
_BUMP_RIGHT = 0x01
_BUMP_LEFT = 0x02
# Packet 45 (spec p. 31): bits 1-4 are the front-left, centre-left, centre-right and
# front-right light bumpers. The outer two (bits 0 and 5, about 65 degrees off the heading)
# see a wall the robot drives along, which is not a reason to slow down.
_LIGHT_AHEAD = 0b011110
# Packet 58 bit 0 (spec p. 32): the robot is making forward progress.
_STASIS = 58


class Tick(NamedTuple):
    """What one frame produced (a NamedTuple: built every frame, where a frozen dataclass
    costs several times as much to build)."""

    pose: Pose  # planner frame, after any correction
    command: WheelCommand  # what to send now (safety applied)
    observation: Observation | None
    events: tuple[SafetyEvent, ...]
    end_run: bool
    passive: bool  # the OI says Passive while we hold Safe: a safety trip, take control again


# Contacts are immutable and a frame's sensors take one of 32 combinations: each is built
# once (a frozen dataclass costs more to build than the frame's other contact work).
_CONTACTS: dict[tuple[int, bool, bool, bool], Contact] = {}


def contact_of(values: Mapping[int, int] | SensorFrame) -> Contact:
    """The contact sensors of one frame: bumpers (7), light bumper (45, C2), cliffs (9-12)."""
    get = values.get
    key = ((get(7) or 0) & (_BUMP_LEFT | _BUMP_RIGHT), bool((get(45) or 0) & _LIGHT_AHEAD),
           bool(get(9) or get(10)), bool(get(11) or get(12)))
    contact = _CONTACTS.get(key)
    if contact is None:
        bumps, near, cliff_left, cliff_right = key
        contact = _CONTACTS[key] = Contact(
            bump_left=bool(bumps & _BUMP_LEFT), bump_right=bool(bumps & _BUMP_RIGHT),
            near=near, cliff_left=cliff_left, cliff_right=cliff_right)
    return contact


class Pilot:
    """Odometry + motion controller + safety supervisor for one run."""

    def __init__(self, model: RobotModel, motion: MotionParams, safety: SafetySupervisor,
                 heading: float = 0.0) -> None:
        self.model: RobotModel = model
        self.odometry = Odometry(model)
        self.motion = MotionController(motion)
        self.safety = safety
        self._heading = heading  # planner-frame heading of the odometry frame's x axis
        self._cos, self._sin = math.cos(heading), math.sin(heading)
        self._dx = self._dy = 0.0  # correction offset, planner frame
        self.pose = Pose(0.0, 0.0, wrap_angle(heading))
        self.paused = False
        self._held = False
        self._stuck = False
        self._driving = False
        self._progress_pose = self.pose
        self._mode_offset: int | None = None
        self.frames = 0

    def to_planner(self, odom: Pose) -> Pose:
        x = self._cos * odom.x - self._sin * odom.y + self._dx
        y = self._sin * odom.x + self._cos * odom.y + self._dy
        return Pose(x, y, wrap_angle(odom.theta + self._heading))

    def adopt(self, pose: Pose) -> None:
        """The robot is really at `pose` (planner frame): shift the frame to agree."""
        self._dx += pose.x - self.pose.x
        self._dy += pose.y - self.pose.y
        self.pose = Pose(pose.x, pose.y, self.pose.theta)

    def begin(self, action: Action) -> None:
        self.motion.begin(action, self.pose)

    def on_frame(self, frame: SensorFrame, now: float) -> Tick:
        self.frames += 1
        self.pose = self.to_planner(self.odometry.update(frame))
        values = frame.values
        contact = contact_of(values)
        if self._stuck:  # no progress while driving: a contact ahead, where progress stopped
            self._stuck = False
            contact = Contact(bump_left=True, bump_right=True, at=self._progress_pose)
        elif (values.get(_STASIS, 1) & 1) or (
                not self._driving and not self.safety.stalled):
            # Where the robot last really moved: not after drives that made no progress,
            # whose odometry is all phantom.
            self._progress_pose = self.pose
        observation = None
        if self.paused or (not self.safety.motion_allowed and not contact.side):
            wanted = STOP
            self._hold()
        else:
            if self._held:
                self.motion.hold()
                self._held = False
            step = self.motion.step(self.pose, contact)
            if step.correction is not None:
                self.adopt(step.correction)
            if step.turn_scale is not None:
                self.odometry.calibrate(step.turn_scale)
                self.pose = self.to_planner(self.odometry.pose)
            wanted, observation = step.command, step.observation
        verdict = self.safety.on_frame(values, now, wanted)
        command = self.safety.permit(wanted)
        self._driving = command.right > 0 and command.left > 0
        if command is not wanted and command != wanted:  # permit() returns it or STOP
            self._hold()
        events = verdict.events
        if events:
            self._note(verdict)
        return Tick(self.pose, command, observation, events, verdict.end_run,
                    self._passive(values.get(35)))

    def _passive(self, mode: int | None) -> bool:
        # Some Roomba 6xx firmware reports the OI mode plus one (open-interface notes): the
        # stream starts right after Safe, so the first report tells which convention holds.
        if mode is None:
            return False
        if self._mode_offset is None:
            self._mode_offset = 1 if mode == OI_MODE_SAFE + 1 else 0
        return mode - self._mode_offset == OI_MODE_PASSIVE

    def check_link(self, now: float) -> Verdict:
        verdict = self.safety.check_link(now)
        if not verdict.motion_allowed:
            self._hold()
        return verdict

    def _hold(self) -> None:
        self._held = True

    def _note(self, verdict: Verdict) -> None:
        if any(e.kind is EventKind.STUCK for e in verdict.events) and self.motion.busy:
            self._stuck = True
