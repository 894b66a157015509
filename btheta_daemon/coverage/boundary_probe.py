"""What one bump tells the boundary follower about the wall: bounds on the tangent there.

The robot has touch only: a bump says its disc touches the boundary where its centre is now
(odometry) and on which bumper (left / front / right). The tangent of the curve its centre
must follow is the contact direction turned a right angle away from the wall side; the
bumper that closed bounds that direction. Written for LDBM (sign +1, wall on the left) and
mirrored by the sign for RDBM.
"""

from __future__ import annotations

import math

from btheta_daemon.coverage.actions import BumpSide
from btheta_daemon.pose import wrap_angle

# How far from the heading (radians) a contact must be for the robot to call it "front"
# (both bumpers): the planner's assumption about the bumper split. The Create's bumper has no
# documented split angle; 15 degrees is the executor's value too.
FRONT_HALF_ANGLE = math.radians(15.0)
# A bump after less than this (metres) made no progress: the wall is ahead at contact.
NO_PROGRESS = 1e-6


def far_side(sign: int) -> BumpSide:
    """The bumper away from the wall (right for LDBM, left for RDBM)."""
    return "right" if sign > 0 else "left"


def most_inward_tangent(heading: float, side: BumpSide, sign: int, turn: float) -> float:
    """The boundary tangent furthest towards the wall that the bump allows.

    The bumper that closed bounds the contact direction (front: within FRONT_HALF_ANGLE of
    the heading; left / right: between that and a right angle); the tangent is the contact
    direction turned a right angle away from the wall side. Starting at its wall-most value
    and probing outwards one turn step at a time finds it to within a step. A side bump on
    the wall side starts one step out, since the heading itself just bumped.
    """
    wall_side = "left" if sign > 0 else "right"
    if side == "front":
        bound = heading + sign * FRONT_HALF_ANGLE
    elif side == wall_side:
        bound = heading + sign * (math.pi / 2) - sign * turn
    else:
        bound = heading - sign * FRONT_HALF_ANGLE
    return wrap_angle(bound - sign * math.pi / 2)


def tangent_bound(heading: float, side: BumpSide, sign: int) -> float:
    """The boundary tangent furthest towards the wall that the bump allows, exactly: a
    drive at heading that bumps before moving has the tangent at least this far out."""
    if side == "front":
        return wrap_angle(heading - sign * (math.pi / 2 - FRONT_HALF_ANGLE))
    if side == far_side(sign):
        return wrap_angle(heading - sign * (math.pi / 2 + FRONT_HALF_ANGLE))
    return heading


def corner_tangent(heading: float, side: BumpSide, sign: int, turn: float,
                   towards: float) -> float:
    """The tangent after circling a corner point and meeting it: square to the direction
    towards that point (radians), one step inwards, clamped into what the bumper allows."""
    guess = towards - sign * math.pi / 2 + sign * turn
    inward = most_inward_tangent(heading, side, sign, turn)
    outward = wrap_angle(inward - sign * (math.pi / 2 - FRONT_HALF_ANGLE - turn))
    # Clamp guess into the arc from outward to inward (turning towards the wall).
    span = wrap_angle(sign * (inward - outward)) % math.tau
    offset = wrap_angle(sign * (guess - outward)) % math.tau
    if offset > span:
        offset = span if offset - span < (math.tau - span) / 2 else 0.0
    return wrap_angle(outward + sign * offset)


def ray_exit(x: float, y: float, heading: float, cx: float, cy: float, reach: float) -> float:
    """How far the ray from (x, y) along heading runs before leaving the circle of radius
    reach around (cx, cy) (at least a small step, if it starts outside)."""
    hx, hy = math.cos(heading), math.sin(heading)
    wx, wy = x - cx, y - cy
    b = wx * hx + wy * hy
    c = wx * wx + wy * wy - reach * reach
    disc = b * b - c
    if disc <= 0.0:
        return 0.25 * reach
    return max(-b + math.sqrt(disc), 0.25 * reach)
