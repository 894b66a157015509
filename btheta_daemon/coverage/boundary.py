"""The boundary mode (section 3.2.1, Algorithm 1): follow an obstacle boundary by touch.

LDBM keeps the boundary on the robot's left, RDBM on its right; everything below is written
for LDBM with side sign +1 (left = counter-clockwise) and mirrored by the sign for RDBM.

The robot only has touch: a bump tells it that its disc touches the boundary where its
centre is now (odometry), and roughly where (left / front / right; boundary_probe.py).
Algorithm 1 reads "turn left while the left sensor finds the obstacle, move r along it; turn
right on a front hit". With touch alone, each step is therefore:
- from a contact, drive along the tangent estimated from the last two contact centres
  (both lie on the curve the centre must follow, so on a straight edge it is exact), turned
  away from the wall by a hair so the drive leaves the wall instead of grazing it; r / 2
  where the contacts of the last 2 r agree on a straight edge, else a short step (under a
  centimetre and a half), so that a wall receding behind a small convex step (a staircase
  edge of a rotated obstacle) is touched again before the robot has left much of the floor
  beside it unswept (Algorithm 1's step of r leaves ~0.5 % of a paper map so);
- a bump before any progress means the wall turns towards the robot: turn away, a degree
  first and doubling up to one step, so that the drive that moves is close to the wall;
- a drive that ends without a bump lost the wall: turn one step towards it and drive r;
  if that misses too (a convex corner), circle the last contact point, aiming just inside
  the circle of radius r around it so that the next drive ends on the corner.
Every bump is a new contact; the loop ends when the robot passes its switch point again
(boundary_loop.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from btheta_daemon.coverage.actions import Bumped, BumpSide
from btheta_daemon.coverage.boundary_loop import LoopWatch
from btheta_daemon.coverage.boundary_mode import BoundaryMode, choose_mode, side_cell
from btheta_daemon.coverage.boundary_probe import (
    FRONT_HALF_ANGLE,
    NO_PROGRESS,
    corner_tangent,
    far_side,
    most_inward_tangent,
    ray_exit,
    tangent_bound,
)
from btheta_daemon.coverage.robot import Behaviour, Robot
from btheta_daemon.coverage.sweep_cells import loop_is_consistent
from btheta_daemon.pose import wrap_angle

__all__ = ["FRONT_HALF_ANGLE", "BoundaryFollower", "BoundaryMode", "choose_mode",
           "most_inward_tangent", "side_cell"]

# The chord between two contacts is trusted as the tangent when at least this many radii
# (both contacts lie on the curve the centre follows, exactly by odometry in the ideal
# executor; 8 mm keeps the chord of two short steps usable).
MIN_CHORD_RADII = 0.05
# The edge counts as straight (drives of SURE_STEP) after this many radii of contacts in a
# row whose chords agreed with the tangent.
STRAIGHT_RADII = 2.0
# First outward turn (radians) of the probes after a drive bumped before moving; it doubles
# with every further probe up to the turn step. A tangent from a chord is off by less than
# a degree mostly, and the drive then stands off the wall by at most this angle's sine.
FINE_TURN = math.radians(1.0)
# Fraction of the tangent angle to the circle around the last contact used when circling
# it: < 1 aims inside the circle so that the drive ends in contact.
PIVOT_AIM = 0.9
# Largest turn (radians) extrapolated from one chord to the next tangent.
MAX_EXTRAPOLATION = math.radians(30.0)
# Drive length along the tangent, in radii, while the edge is not known straight (rounding
# a corner, or along a jagged edge). The floor a drive leaves unswept past a convex step
# grows with its length: on the paper maps (2.4 cm pixels) slivers beside staircase edges
# kept ~0.5 % of the area unswept at 0.5 r, ~0.08 % at 0.15 r, ~0.04 % at 0.1 r and ~0.01 %
# at 0.085 r (under half a pixel; measured with btheta bench), for more, shorter drives.
CORNER_STEP = 0.085
# Drive length along the tangent, in radii, along an edge known straight. Algorithm 1's
# step of r overshoots a convex corner by up to r: beside a passage a few cm wider than
# the robot the far wall then catches the disc before it has circled the corner.
SURE_STEP = 0.5
# The seek after a drive along the wall goes this many times the distance after which it
# should meet the wall again, within [SEEK_MIN, 1] radii.
SEEK_SLACK = 2.0
SEEK_MIN = 0.15
# Outward error (radians) assumed for a tangent taken from a chord between two contacts.
CHORD_ERROR = math.radians(0.5)
# A circling drive ends this many radii from the point it circles: far enough to meet the
# corner it aims at, not so far that it reaches across a passage to another obstacle, nor
# (when the point circled lies a little off the true corner) far off the wall round it.
PIVOT_REACH_RADII = 1.1
# The most a circling drive turns towards the wall from the drive before it (radians).
MAX_PIVOT_TURN = math.radians(90.0)
# A probe squeezing between the wall and an obstacle on the far side counts as blocked when
# it bumps within this many radii: the robot only shuffled in the wedge between the two.
SQUEEZE_MIN_RADII = 0.25
# The most (radians) a squeeze turns towards the wall before it calls the passage closed.
MAX_SQUEEZE = math.radians(90.0)
# The follower gives up (stuck) after this many drives in a row that each moved less than
# STALL_TRAVEL_RADII: several full turns of probing at one spot.
MAX_STALLED_DRIVES = 200
STALL_TRAVEL_RADII = 0.05
# Seeks without a contact before the follower gives up (it has lost the boundary).
MAX_SEEKS = 16
# Wedged (a full turn of probes from one spot, or MAX_STALLED_DRIVES, without a way on):
# e.g. the disc touches both sides of a passage exactly as wide as itself, where only the
# way along it is free, a direction no probe of a turn step finds. The follower backs out
# along its own path this many radii (swept, so free; far enough that the far side's corner
# no longer pins it) and circles the far side from there: the passage is a dead end.
WEDGE_BACK_RADII = 0.25
# A second wedge within this many radii of an earlier one of the same follow: backing out
# did not get it round, give the loop up.
WEDGE_SAME_RADII = 0.5


@dataclass(slots=True)
class _Trace:
    """The follower's state: last contact centre, the tangent there, seeks since."""

    contact: tuple[float, float]
    tangent: float
    seeks: int = 0
    spun: float = 0.0
    # True while the robot rounds a convex corner (its last contact came from a pivot):
    # short drives, and a lost contact goes straight to circling.
    cornering: bool = True
    # How far (radians) the tangent estimate may lie outwards of the true one.
    error: float = 0.0
    # Length of the last drive along the tangent.
    out_length: float = 0.0
    # Probes that bumped before moving since the last contact.
    probes: int = 0
    # Travel along contacts in a row whose chords agreed with the tangent (a straight edge).
    straight: float = 0.0
    # After a far-side contact without progress: the bump that started the squeeze towards
    # the wall (heading, side, tangent then), how far it has turned, and whether a squeeze
    # at this contact already failed (the passage is closed: the old way round applies).
    squeeze: tuple[float, BumpSide, float] | None = None
    squeezed: float = 0.0
    squeeze_failed: bool = False


class BoundaryFollower:
    """One boundary loop from a switch point back to it (Algorithm 1, touch only)."""

    def __init__(self, robot: Robot, mode: BoundaryMode, bump: Bumped) -> None:
        self.robot = robot
        self.mode = mode
        self.sign = 1 if mode == "ldbm" else -1
        p = robot.params
        self.step = p.radius
        self.turn = math.radians(p.boundary_turn_step)
        self.bias = math.radians(p.boundary_bias)
        self.limit = p.max_boundary_diameters * p.diameter
        self.start = (bump.pose.x, bump.pose.y)
        self.trace = _Trace(self.start, most_inward_tangent(
            bump.pose.theta, bump.side, self.sign, self.turn), error=self.turn)
        self.travelled = 0.0
        # Drives in a row that moved (almost) nothing.
        self._stalled = 0
        self._last_square = self.start
        self.path: list[tuple[float, float]] = [self.start]
        self.loop = LoopWatch(self.start, self.step, self.path)
        # Where the follower was wedged and backed out from.
        self._wedges: list[tuple[float, float]] = []
        # Once the loop closed: the way back along the path to the switch point (empty
        # when the loop closed there), which the disc swept free.
        self.home: list[tuple[float, float]] = []

    def run(self) -> Behaviour[bool]:
        """Follow until the loop closes (True; the way back to the switch point is then
        `home`) or the boundary is lost (False)."""
        robot = self.robot
        robot.b.add(*self.start)
        while True:
            heading, distance = self._next_motion()
            before = robot.xy
            obs = yield from robot.drive(heading, distance, "boundary")
            moved = math.dist(before, robot.xy)
            self.travelled += moved
            if moved > 0.0:
                self.path.append(robot.xy)
            self._lay_squares()
            if self.loop.closed(before, robot.xy, self.travelled):
                first = self.loop.cycle_start
                cycle = self.path[first:]
                if loop_is_consistent(robot, cycle, self.mode):
                    robot.loops.append((cycle, self.mode))
                # The caller drives it back to the switch point the way it came.
                self.home = self.path[first::-1] if first > 0 else []
                return True
            if self.travelled > self.limit:
                return False
            self._stalled = 0 if moved > STALL_TRAVEL_RADII * self.step else self._stalled + 1
            if self._stalled > MAX_STALLED_DRIVES or (
                    isinstance(obs, Bumped) and not self._on_bump(obs, moved)):
                # Odometry says it has been turning on the spot: wedged; back out once,
                # else give the loop up.
                if not (yield from self._back_out()):
                    return False
                continue
            if isinstance(obs, Bumped):
                continue
            self.trace.squeeze = None
            self.trace.squeeze_failed = False
            if self.trace.seeks == 0:
                self.trace.out_length = moved
            self.trace.seeks += 1
            if self.trace.seeks > MAX_SEEKS:
                return False

    def _next_motion(self) -> tuple[float, float]:
        t, s = self.trace, self.sign
        if t.seeks == 0:
            sure = (not t.cornering and t.error <= CHORD_ERROR
                    and t.straight >= STRAIGHT_RADII * self.step)
            return t.tangent - s * self.bias, self.step * (SURE_STEP if sure else CORNER_STEP)
        if t.seeks == 1 and not t.cornering:
            # Twice the turn step: the tangent may lie up to a step outwards of the wall.
            # On along the wall the drive ends in contact after about the gap the drive
            # along the tangent opened over the sine of the closing angle; much further on
            # the wall has ended (a convex corner) and circling is what finds it.
            seek = 2.0 * self.turn + t.error
            gap = t.out_length * math.sin(self.bias + t.error)
            closing = max(seek - t.error, 1e-3)
            expected = gap / math.sin(closing)
            distance = max(SEEK_MIN, min(1.0, SEEK_SLACK * expected / self.step)) * self.step
            return t.tangent + s * seek, distance
        return self._pivot()

    def _pivot(self) -> tuple[float, float]:
        """Circle the last contact point, aiming just inside the circle of radius r."""
        t, s, r = self.trace, self.sign, self.step
        normal = t.tangent + s * math.pi / 2
        kx = t.contact[0] + r * math.cos(normal)
        ky = t.contact[1] + r * math.sin(normal)
        x, y = self.robot.xy
        rho = math.hypot(kx - x, ky - y)
        if rho <= r * (1.0 + 1e-6):
            return self.robot.pose.theta + s * self.turn * t.seeks, r
        psi = math.atan2(ky - y, kx - x)
        heading = psi - s * math.asin(r / rho) * PIVOT_AIM
        # Never turn further than square towards the wall from the last drive: circling is
        # forwards, with the boundary kept on its side.
        last = self.robot.pose.theta
        turn = s * wrap_angle(heading - last)
        if turn > MAX_PIVOT_TURN:
            heading = last + s * MAX_PIVOT_TURN
        return heading, ray_exit(x, y, heading, kx, ky, PIVOT_REACH_RADII * r)

    def _on_bump(self, obs: Bumped, moved: float) -> bool:
        """Update the trace on a bump; False when the follower is stuck turning."""
        t, s = self.trace, self.sign
        heading = obs.pose.theta
        if t.squeeze is not None and t.seeks == 0 and moved <= SQUEEZE_MIN_RADII * self.step:
            return self._squeeze_on(obs)
        if t.seeks == 0:
            far = obs.side == far_side(s)
            if moved <= NO_PROGRESS and far and not t.squeeze_failed:
                # Wall on one side, an obstacle on the other: a passage. The way on (if the
                # disc fits) lies between them, so turn towards the wall step by step.
                t.squeeze = (heading, obs.side, t.tangent)
                t.squeezed = 0.0
                return self._squeeze_on(obs)
            if moved <= NO_PROGRESS:
                # Algorithm 1's "turn while the sensor finds the obstacle": the drive along
                # the tangent estimate went into the wall, so the tangent lies further out:
                # a degree first, doubling with every probe up to the turn step (a chord's
                # tangent is off by little), and at least as far as the bumper allows
                # (a front or far-side contact lies more than a right angle round). A
                # far-side contact here means a passage too narrow to probe through:
                # turning on out of it is the boundary's way round (a dead end).
                t.probes += 1
                t.straight = 0.0
                step = min(self.turn, FINE_TURN * 2 ** (t.probes - 1))
                least = tangent_bound(heading, obs.side, s)
                out = max(step, s * wrap_angle(t.tangent - least))
                t.error = max(t.error, step)
                return self._turn(wrap_angle(t.tangent - s * out))
        if obs.side == far_side(s):
            # Something on the far side after some progress (a passage, or a corner of one
            # met while circling): lean towards the wall, keeping the boundary followed
            # on its side; turning out of the passage is for when the squeeze fails.
            return self._turn(wrap_angle(heading + s * self.turn))
        here = self.robot.xy
        chord = math.dist(t.contact, here)
        # One free drive since the last contact and then this one: both lie on the curve
        # the centre follows, close together.
        tracking = t.seeks == 1
        if tracking and obs.side != "front" and chord >= MIN_CHORD_RADII * self.step:
            # Tracking: both contacts lie on the curve the centre follows. The chord is the
            # mean of the tangents at its ends (arc model), so extrapolate the turn.
            direction = math.atan2(here[1] - t.contact[1], here[0] - t.contact[0])
            turn = max(-MAX_EXTRAPOLATION, min(MAX_EXTRAPOLATION,
                                              wrap_angle(direction - t.tangent)))
            t.tangent = wrap_angle(direction + turn)
            t.error = CHORD_ERROR
            t.cornering = abs(turn) > self.turn
            t.straight = 0.0 if t.cornering else t.straight + chord
        elif t.seeks >= 2 and obs.side != "front":
            t.straight = 0.0
            # Circling a corner point and meeting it: the contact is most likely that point,
            # so the tangent is square to the line to it. Start probing a step inwards of
            # that, within what the bumper allows.
            t.tangent = self._corner_tangent(heading, obs.side, here)
            t.error = self.turn
        else:
            t.straight = 0.0
            t.tangent = most_inward_tangent(heading, obs.side, s, self.turn)
            t.error = self.turn
            t.cornering = t.seeks >= 2 or (t.seeks == 1 and t.cornering)
        t.contact = here
        t.seeks = 0
        t.spun = 0.0
        t.probes = 0
        t.squeeze = None
        if moved > SQUEEZE_MIN_RADII * self.step:
            # Shuffling in the wedge of a closed passage is no way on: squeeze there once.
            t.squeeze_failed = False
        return True

    def _squeeze_on(self, obs: Bumped) -> bool:
        """One more step towards the wall while the far side blocks; when the wall side
        blocks too (or the turn is used up) the passage is closed for the disc: turn out of
        it from the first far-side contact, Algorithm 1's way round a dead end."""
        t, s = self.trace, self.sign
        assert t.squeeze is not None
        far = obs.side == far_side(s)
        if far and t.squeezed + self.turn <= MAX_SQUEEZE:
            t.squeezed += self.turn
            return self._turn(wrap_angle(t.squeeze[2] + s * t.squeezed))
        heading, side, tangent = t.squeeze
        t.squeeze = None
        t.squeeze_failed = True
        t.probes += 1
        least = most_inward_tangent(heading, side, s, self.turn)
        out = max(self.turn, s * wrap_angle(tangent - least))
        t.error = max(t.error, self.turn)
        return self._turn(wrap_angle(tangent - s * out))

    def _back_out(self) -> Behaviour[bool]:
        """Out of a wedge: back along the path WEDGE_BACK_RADII, then circle the far side
        (the point a radius from the wedge on the follow side of the way back). False when
        it was wedged here before or has no path to back along."""
        robot, t = self.robot, self.trace
        here = robot.xy
        limit = WEDGE_SAME_RADII * self.step
        back = _back_along(self.path, WEDGE_BACK_RADII * self.step)
        if not back or any(math.dist(here, w) <= limit for w in self._wedges):
            return False
        self._wedges.append(here)
        obs = yield from robot.follow(back, "boundary")
        driven = back if not isinstance(obs, Bumped) else [robot.xy]
        before = here
        for point in driven:
            self.travelled += math.dist(before, point)
            self.path.append(point)
            # Indexed for later loop tests; a way back cannot close the loop itself.
            self.loop.closed(before, point, self.travelled)
            before = point
        last = self.path[-2] if len(self.path) >= 2 else here
        away = math.atan2(robot.xy[1] - last[1], robot.xy[0] - last[0])
        t.contact, t.tangent = here, away
        t.seeks, t.cornering, t.error = 1, True, self.turn
        t.squeeze, t.squeeze_failed, t.probes, t.spun, t.straight = None, False, 0, 0.0, 0.0
        self._stalled = 0
        return True

    def _corner_tangent(self, heading: float, side: BumpSide, here: tuple[float, float]
                        ) -> float:
        t, s, r = self.trace, self.sign, self.step
        normal = t.tangent + s * math.pi / 2
        kx = t.contact[0] + r * math.cos(normal)
        ky = t.contact[1] + r * math.sin(normal)
        towards = math.atan2(ky - here[1], kx - here[0])
        return corner_tangent(heading, side, s, self.turn, towards)

    def _turn(self, tangent: float) -> bool:
        t = self.trace
        t.tangent = tangent
        t.seeks = 0
        t.spun += self.turn
        return t.spun <= 2.0 * math.pi

    def _lay_squares(self) -> None:
        x, y = self.robot.xy
        if math.dist(self._last_square, (x, y)) >= self.step * 0.999:
            self.robot.b.add(x, y)
            self._last_square = (x, y)


def _back_along(path: list[tuple[float, float]], length: float) -> list[tuple[float, float]]:
    """The path's points back from its end over `length` of travel (the last one cut at
    that length); empty when the path has no length."""
    out: list[tuple[float, float]] = []
    left = length
    for k in range(len(path) - 1, 0, -1):
        b, a = path[k], path[k - 1]
        seg = math.dist(a, b)
        if seg >= left:
            u = left / seg
            out.append((b[0] + u * (a[0] - b[0]), b[1] + u * (a[1] - b[1])))
            return out
        if seg > 0.0:
            out.append(a)
        left -= seg
    return out
