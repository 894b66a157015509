"""Sans-IO motion controller: executes one planner Action on the robot, frame by frame.

Each stream frame the runner calls `step(pose, contact)` with the odometry pose (planner
frame) and what the bumpers say; the controller answers with the Drive Direct command for
this frame and, when the action is over and the robot stands still, the Observation for the
planner. With no action active the answer is always STOP, so no velocity is ever left
running that nobody watches.

Contact semantics follow the ideal executor: an Advance ends at the first contact, reporting
the side and the distance travelled to the contact, and the robot stays in contact (the
reported pose is the contact pose plus any slide along the obstacle, the phantom odometry of
wheels turning against the wall removed). An Advance that starts with the bumper already
pressed ends at once with travelled 0, as the ideal executor's does when its disc is moved
into the obstacle it touches. Only a cliff makes the robot back off: the stopping distance
past the edge plus `params.backoff`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache

from btheta_daemon.coverage.actions import (
    Action,
    Advance,
    Bumped,
    BumpSide,
    Completed,
    FollowPath,
    Observation,
    Rotate,
)
from btheta_daemon.daemon.calibration import SpinCalibration
from btheta_daemon.daemon.primitives import (
    STOP,
    MotionParams,
    Primitive,
    Straight,
    TurnTo,
    WheelCommand,
    wheel_command,
)
from btheta_daemon.pose import Pose, wrap_angle

# Waypoints closer than this to the robot are already reached: a turn towards a point a
# millimetre away would point anywhere.
_REACHED = 0.002
# The kind of motion that drives at boundary_speed (config.drive.boundary_speed).
_BOUNDARY = "boundary"



@dataclass(frozen=True, slots=True)
class Contact:
    """What the contact sensors say this frame (from packet 7, 45 and the cliff packets)."""

    bump_left: bool = False
    bump_right: bool = False
    near: bool = False  # Create 2 light bumper: something close ahead, slow down
    cliff_left: bool = False
    cliff_right: bool = False
    # Where the contact really happened when known better than the current odometry (a
    # stuck robot: the pose where forward progress stopped).
    at: Pose | None = None

    @property
    def felt(self) -> bool:
        """The bumper switches themselves say so: only a contact inferred from no
        progress comes with the place it happened (`at`)."""
        return self.at is None

    @property
    def side(self) -> BumpSide | None:
        left = self.bump_left or self.cliff_left
        right = self.bump_right or self.cliff_right
        if left and right:
            return "front"
        if left:
            return "left"
        if right:
            return "right"
        return None


NO_CONTACT = Contact()


@dataclass(frozen=True, slots=True)
class MotionStep:
    """This frame's command; the Observation when the action is over; and, after a wall
    contact, the pose the robot is really at (planner frame) for the odometry to adopt."""

    command: WheelCommand
    observation: Observation | None = None
    correction: Pose | None = None
    # A turn scale measured this frame (daemon/calibration.py) for the odometry to adopt.
    turn_scale: float | None = None


def _command_step(command: WheelCommand) -> MotionStep:
    """The step that only carries this command (most frames are one)."""
    return _step_of(command.right, command.left)


@lru_cache(maxsize=1 << 16)
def _step_of(right: int, left: int) -> MotionStep:
    return MotionStep(wheel_command(right, left))


@dataclass(frozen=True, slots=True)
class _Hit:
    side: BumpSide
    travelled: float  # over the whole action, to the contact
    progress: float  # along the segment when the contact was felt
    pose: Pose  # where the contact was felt
    blocked: bool  # a bumper (the robot cannot go on), not only a cliff sensor
    felt: bool  # the bumper switches themselves (not a contact inferred from stasis)


class MotionController:
    """Runs the primitives of one Action at a time; idle means wheels at 0."""

    def __init__(self, params: MotionParams) -> None:
        self._p = params
        self._action: Action | None = None
        self._plan: Iterator[Primitive] | None = None
        self._current: Primitive | None = None
        self._hit: _Hit | None = None
        self._backing_off = False
        self._travelled = 0.0
        # The last heading a turn aimed at: an Advance holds it exactly rather than the
        # measured heading, which is up to a tolerance off (the ideal executor's geometry).
        self._aim: float | None = None
        self._pose_now = Pose(0.0, 0.0, 0.0)
        self._spins = 0  # calibration spins made
        self.calibrated = False

    @property
    def busy(self) -> bool:
        return self._action is not None

    @property
    def action(self) -> Action | None:
        return self._action

    def begin(self, action: Action, pose: Pose) -> None:
        """Start executing an action from the current pose."""
        if self._action is not None:
            raise RuntimeError("motion controller is busy with another action")
        self._action = action
        self._hit = None
        self._backing_off = False
        self._travelled = 0.0
        self._pose_now = pose
        self._plan = self._primitives(action, pose)
        self._current = None

    def hold(self) -> None:
        """The wheels were held at 0 from outside for a while; resume from rest."""
        if self._current is not None:
            self._current.hold()

    def cancel(self) -> None:
        """Drop the action (stop, pause, shutdown); the next step commands STOP."""
        self._action = self._plan = self._current = None

    def step(self, pose: Pose, contact: Contact = NO_CONTACT) -> MotionStep:
        if self._action is None or self._plan is None:
            return _command_step(STOP)
        self._pose_now = pose
        correction: Pose | None = None
        if self._current is None:
            self._current = next(self._plan, None)
        # Contact first, before a new straight sends its first command: a bumper already
        # pressed ends the advance with travelled 0 and no phantom motion.
        self._check_contact(pose, contact)
        while True:
            if self._current is None:
                self._current = next(self._plan, None)
                if self._current is None:
                    return MotionStep(STOP, self._finish(pose), correction)
            if isinstance(self._current, Straight):
                self._current.slow = contact.near
            elif isinstance(self._current, SpinCalibration):
                self._current.switches = (contact.bump_left, contact.bump_right)
            command = self._current.step(pose)
            if command is not None:
                if correction is None:
                    return _command_step(command)
                return MotionStep(command, None, correction)
            spin = self._current
            fixed = self._segment_done(pose)
            if isinstance(spin, SpinCalibration):
                # Stand still this frame: the odometry adopts the scale before the turn
                # back to the heading the planner expects.
                self.calibrated = self.calibrated or spin.scale is not None
                return MotionStep(STOP, None, correction, turn_scale=spin.scale)
            if fixed is not None:
                correction = pose = self._pose_now = fixed

    def _check_contact(self, pose: Pose, contact: Contact) -> None:
        seg = self._current
        side = contact.side
        if side is None or self._hit is not None or not isinstance(seg, Straight):
            return
        if seg.distance <= 0.0 or seg.stopping:
            return  # the bumper faces forward; contact while reversing is the last hit's
        progress = max(0.0, seg.progress(pose))
        blocked = contact.bump_left or contact.bump_right
        if contact.at is not None:
            progress = max(0.0, min(progress, seg.progress(contact.at)))
        where = contact.at if contact.at is not None else pose
        self._hit = _Hit(side, self._travelled + progress, progress, where, blocked,
                         felt=contact.felt)
        seg.stop()

    def _segment_done(self, pose: Pose) -> Pose | None:
        """The current primitive is over; returns a corrected pose after a wall contact."""
        seg = self._current
        self._current = None
        hit = self._hit
        if not isinstance(seg, Straight):
            return None
        if hit is None:
            self._travelled += seg.progress(pose)
            return None
        if self._backing_off:
            return None
        self._backing_off = True
        if hit.blocked:
            # Against a wall the wheels kept turning while the robot decelerated, and the
            # encoders count wheel rotation: that forward odometry is phantom. The robot is
            # where it was when the bumper closed (the contact blocks it). It stays there,
            # in contact, as the ideal executor's disc does: the boundary follower's next
            # probe relies on it (a probe into the wall bumps at once, travelled 0).
            self._plan = iter(self._calibration(hit, seg.heading))
            return self._slid(hit, pose, seg.heading)
        # Over a cliff edge nothing blocks: back off the stopping distance and the margin.
        coasted = max(0.0, seg.progress(pose) - hit.progress)
        back = Straight(pose, seg.heading, -(coasted + self._p.backoff),
                        self._p.boundary_speed, self._p)
        self._plan = iter([back])
        return None

    def _slid(self, hit: _Hit, pose: Pose, heading: float) -> Pose:
        """Where the robot is after a blocked contact: the contact pose, plus the part of
        the motion since then that runs along the obstacle.

        While the wheels stop, a robot touching an obstacle at an angle slides along it
        (measured on the simulator: nearly all of a grazing contact's wheel travel is real).
        Dropping that slide, as resetting to the contact pose would, lost about 0.7 mm per
        side bump; over the thousands of the boundary follower's probes the odometry drifted
        55 cm on paper-300-01. Only the push into the obstacle is phantom. A single switch
        says the contact is to that side, at `side_contact_bearing` off the heading; both
        switches, or a contact inferred from stasis, say it is straight ahead.
        """
        if hit.side == "front" or not hit.felt:
            return Pose(hit.pose.x, hit.pose.y, pose.theta)
        bearing = self._p.side_contact_bearing
        normal = heading + (bearing if hit.side == "left" else -bearing)
        nx, ny = math.cos(normal), math.sin(normal)
        dx, dy = pose.x - hit.pose.x, pose.y - hit.pose.y
        into = dx * nx + dy * ny
        if into > 0.0:
            dx, dy = dx - into * nx, dy - into * ny
        return Pose(hit.pose.x + dx, hit.pose.y + dy, pose.theta)

    def _calibration(self, hit: _Hit, heading: float) -> list[Primitive]:
        """A spin against the obstacle just touched head-on, while the turn scale is not
        known yet (daemon/calibration.py), then back to the heading of the drive."""
        if (self.calibrated or self._spins >= self._p.calibration_spins
                or hit.side != "front" or not hit.felt):
            return []
        self._spins += 1
        return [SpinCalibration(self._p), TurnTo(heading, self._p)]

    def _finish(self, pose: Pose) -> Observation:
        hit = self._hit
        self._action = self._plan = self._current = None
        if hit is not None:
            return Bumped(pose, hit.side, hit.travelled)
        return Completed(pose)

    def _primitives(self, action: Action, pose: Pose) -> Iterator[Primitive]:
        if isinstance(action, Rotate):
            yield self._turn(action.heading)
        elif isinstance(action, Advance):
            yield self._straight(pose, action.distance, action.kind)
        elif isinstance(action, FollowPath):
            yield from self._follow(action)
        else:
            raise ValueError(f"not a motion action: {action!r}")

    def _turn(self, heading: float) -> TurnTo:
        self._aim = wrap_angle(heading)
        return TurnTo(heading, self._p)

    def _straight(self, pose: Pose, distance: float, kind: str) -> Straight:
        heading = pose.theta
        if self._aim is not None and abs(wrap_angle(self._aim - pose.theta)) <= (
                2.0 * self._p.heading_tolerance):
            heading = self._aim
        speed = self._p.boundary_speed if kind == _BOUNDARY else self._p.speed
        return Straight(pose, heading, distance, speed, self._p)

    def _follow(self, action: FollowPath) -> Iterator[Primitive]:
        # Eqs. 12-13: turn to beta_i towards the next point, then advance l_i. Both are
        # computed from the pose actually reached, so errors do not accumulate.
        for px, py in action.points:
            pose = self._pose_now
            dx, dy = px - pose.x, py - pose.y
            length = math.hypot(dx, dy)
            if length < _REACHED:
                continue
            yield self._turn(math.atan2(dy, dx))
            pose = self._pose_now
            dx, dy = px - pose.x, py - pose.y
            length = math.hypot(dx, dy)
            yield self._straight(pose, length, action.kind)

