"""The final gap sweep (beyond the paper): after the last region, visit the patches the
robot's own record (SweptMap) says no motion swept, on the free side of the followed
boundaries (coverage/gaps.py finds them).

Small patches are driven onto from the nearest reachable covered cell; large ones (a region
M's grid could not reach, e.g. behind a passage narrower than two cells) are covered with
B-Theta* on a grid laid where the robot is. A patch is only visited when the trip is worth
it: at most GAP_TRIP_DIAMETERS_PER_CELL diameters of travel per raster cell it holds.

Once a boundary follow gave up, the followed boundaries no longer bound all the floor left:
the edges of unswept floor where the robot touched nothing (frontiers, gaps.find_frontiers)
are explored too, by driving on into them and covering what lies beyond.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable
from functools import partial
from itertools import chain
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from btheta_daemon.coverage.actions import Bumped
from btheta_daemon.coverage.boundary_mode import BoundaryMode
from btheta_daemon.coverage.boustrophedon import boustrophedon
from btheta_daemon.coverage.gaps import Gap, find_frontiers, find_gaps
from btheta_daemon.coverage.margin_way import margin_way
from btheta_daemon.coverage.model_m import Cell, ModelM
from btheta_daemon.coverage.path_memo import PathMemo, box, box_gap, run_of, until_count
from btheta_daemon.coverage.robot import Behaviour
from btheta_daemon.coverage.route_follow import WayIn, follow_route, other_side, rest_after
from btheta_daemon.coverage.sweep_cells import mark_obstacle_cells
from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.coverage.swept_route import Reach, reach, shortcut, strict_mask

if TYPE_CHECKING:
    from btheta_daemon.coverage.planner import BThetaPlanner

# A gap is visited from a covered cell at most this many cells away from it.
GAP_ANCHOR_CELLS = 3
# Gaps of at least this many swept-raster cells (a hundred make one cell of M) are covered
# as a region of their own rather than by one drive.
LARGE_GAP_CELLS = 100
# A way in along a followed boundary ends where the path comes within this many cells of
# the patch (the robot drives onto it from there).
ROUTE_ARRIVE_CELLS = 0.5
# A way in at most this many times the straight distance to its end is taken as it is.
DETOUR_RATIO = 1.5
# A patch is left out when this share of it has been swept since it was found.
SWEPT_ALREADY = 0.5
# Ways in tried for a large gap that the first could not enter.
LARGE_GAP_TRIES = 4
# A large gap counts as entered when its cover swept at least this share of it (part of a
# large patch may be an obstacle no closed loop has claimed; a passage too narrow to enter
# sweeps next to nothing).
ENTERED_SHARE = 0.1
# The most travel (diameters, there and back) a gap is worth per raster cell it holds. A
# raster cell is d^2 / 100; a paper-sized map is some 3500 cells of M, so one raster cell is
# about 3e-6 of the area while a diameter is about 1e-3 of a typical path.
GAP_TRIP_DIAMETERS_PER_CELL = 4.0
# Metres beyond a distance limit by which two bounding boxes must lie apart before the
# points in them are taken to lie beyond the limit without measuring (against rounding).
BOX_SLACK = 1e-9
# Searches over swept floor kept (each some megabytes): visits from one cell alternate
# between a few masks.
SEARCHES_KEPT = 3
# A frontier (edge cells of unswept floor nothing explains) counts once it has this many
# raster cells: a passage the disc could use is ten wide.
FRONTIER_MIN_CELLS = 3
# An edge cell within this many radii of a contact is explained: the robot touched
# something there (the contact's position is known to about a radius from the bumper side).
CONTACT_CLEAR_RADII = 1.0
# A frontier is driven onto from the nearest place within this many diameters of it where
# the disc stood on swept floor.
APPROACH_DIAMETERS = 2.0
# A contact explains an edge cell when the direction to it from the centre lies within this
# (radians) of the direction across the edge there.
CONTACT_FACING = math.radians(60.0)
# The most frontiers one run explores (each may start a cover of its own).
MAX_FRONTIER_VISITS = 200
# Visits to one frontier: one still there after a visit (the bump explained only the point
# aimed at, e.g. the narrow mouth of a wedge the disc gets into further along) is aimed at
# again, at its point then nearest.
FRONTIER_TRIES = 3
# Covered cells (the nearest first) tried as the way home over swept floor's goal.
HOME_TRIES = 3
# Shortcuts kept (a few ways in per search).
SHORTCUTS_KEPT = 8


class GapSweep:
    """The gap sweep of one planner (it reads and drives through the planner's robot)."""

    def __init__(self, planner: BThetaPlanner) -> None:
        self.planner = planner
        self._memo = PathMemo()
        # The last searches over swept floor: where from, over what mask, the answer.
        self._searches: list[tuple[tuple[object, ...], np.ndarray, Reach | None]] = []
        self._shortcuts: list[tuple[Reach | None, tuple[float, float],
                                    list[tuple[float, float]],
                                    tuple[float, list[tuple[float, float]]]]] = []
        # The way back from a large patch's cover to the cell it was entered from, driven
        # only when another patch needs the robot back on M: after the last one it stays.
        self._home: list[Callable[[], Behaviour[object]]] = []
        self._contacts: tuple[cKDTree, np.ndarray] | None = None

    def _go_home(self) -> Behaviour[None]:
        legs, self._home = self._home, []
        for leg in legs:
            yield from leg()

    def run(self, here: Cell) -> Behaviour[Cell]:
        """Visit every unswept patch on the free side of the followed boundaries: drive onto
        small ones; cover large ones (a region M's grid could not reach, e.g. through a
        passage narrower than two cells) with B-Theta* on a grid laid where the robot is.
        Returns the cell of M the robot ends on."""
        robot = self.planner.robot
        tried: set[tuple[int, int]] = set()
        # Anchors the robot could not get to: the patch is aimed at from another cell.
        failed: set[Cell] = set()
        # The patches that are frontiers (explored, not swept), by their key.
        fronts: set[tuple[int, int]] = set()
        visits: Counter[tuple[int, int]] = Counter()
        while True:
            anchors: dict[Cell, list[tuple[tuple[int, int], Gap]]] = {}
            reach = sorted(_reachable(robot.m, here) - failed)
            tree = cKDTree(np.asarray([robot.m.centre(c) for c in reach])) if reach else None
            for found, frontier in self._patches(len(fronts)):
                key = robot.swept.index(*found.target)
                if key in tried:
                    continue
                if frontier:
                    fronts.add(key)
                aimed = self._anchor(found, reach, tree)
                if aimed is None:
                    aimed = self._loop_anchor(found, reach, tree)
                if aimed is None and frontier and tree is not None:
                    # Floor a cover on a grid of its own swept may lie far from every
                    # cell of M: the way over swept floor from the nearest one gets there.
                    aimed = (reach[int(tree.query(found.target)[1])], found)
                if aimed is None:
                    tried.add(key)
                else:
                    anchors.setdefault(aimed[0], []).append((key, aimed[1]))
            if not anchors:
                return here
            yield from self._go_home()
            here = yield from self.planner.recentre(here)
            here = yield from self._home_over_swept(here)
            result = self.planner.search(here, list(anchors))
            if result is None:
                return here
            if result.cost > self._budget(gap for _, gap in anchors[result.goal]):
                # Too far for what is left there: never mind those patches.
                tried.update(key for key, _ in anchors[result.goal])
                continue
            here = yield from self.planner.backtrack(here, result)
            # One visit per patch (FRONTIER_TRIES per frontier), whatever it achieves;
            # when the way there failed, the patch is aimed at again from another cell.
            if here == result.goal:
                for key, _ in anchors[result.goal]:
                    visits[key] += 1
                    if key not in fronts or visits[key] >= FRONTIER_TRIES:
                        tried.add(key)
            else:
                failed.add(result.goal)
            for key, gap in anchors.get(here, []):
                if key in fronts:
                    yield from self._explore(here, gap)
                # An earlier visit (a large patch's cover) may have swept this one.
                elif self._swept_share(gap) < SWEPT_ALREADY:
                    yield from self._visit(here, gap)

    def _patches(self, explored: int) -> list[tuple[Gap, bool]]:
        """The patches to visit, each with whether it is a frontier: those only once a
        boundary follow ended without closing its loop (else every boundary is known) and
        while fewer than MAX_FRONTIER_VISITS were explored."""
        robot = self.planner.robot
        # The loops' polygons the boustrophedon filled already.
        sides = self.planner.mover.sides
        found = [(gap, False) for gap in find_gaps(robot.swept, robot.loops, cache=sides)]
        # A follow that gave up or stopped on a known boundary closed no loop round what
        # it followed: the floor beyond may be bounded by nothing the robot knows.
        stats = robot.stats
        if (self.planner.params.frontiers and stats.boundary_aborts + stats.boundary_stops > 0
                and explored < MAX_FRONTIER_VISITS):
            found += [(gap, True) for gap in find_frontiers(
                robot.swept, robot.loops, self._explained, FRONTIER_MIN_CELLS,
                LARGE_GAP_CELLS, sides)]
        return found

    def _explained(self, points: np.ndarray, across: np.ndarray) -> np.ndarray:
        """Which edge points the robot found obstacle at: near a contact, or on the obstacle
        side of a followed boundary (closed or not), with the obstacle ahead across the
        edge (within CONTACT_FACING) and not to one side, as in a passage's mouth."""
        robot = self.planner.robot
        clear = np.zeros(len(points), dtype=bool)
        found = self._contact_index()
        if found is not None:
            tree, contacts = found
            near = tree.query_ball_point(points, CONTACT_CLEAR_RADII * robot.params.radius)
            counts = np.fromiter(map(len, near), dtype=np.intp, count=len(near))
            # One (edge point, contact) pair per contact near each point.
            which = np.repeat(np.arange(len(near)), counts)
            hits = np.fromiter(chain.from_iterable(near), dtype=np.intp,
                               count=int(counts.sum()))
            turn = np.angle(np.exp(1j * (contacts[hits, 2] - across[which])))
            clear[which[np.abs(turn) <= CONTACT_FACING]] = True
        memory = self.planner.mover.memory
        for k in np.flatnonzero(~clear).tolist():
            clear[k] = memory.beyond(float(points[k, 0]), float(points[k, 1]),
                                     float(across[k]))
        return clear

    def _contact_index(self) -> tuple[cKDTree, np.ndarray] | None:
        """The robot's contacts as an array and a KD-tree of their points, built again only
        when contacts were added (the list only grows); None before the first."""
        contacts = self.planner.robot.contacts
        if not contacts:
            return None
        if self._contacts is None or len(self._contacts[1]) != len(contacts):
            array = np.asarray(contacts)
            self._contacts = (cKDTree(array[:, :2]), array)
        return self._contacts

    def _explore(self, here: Cell, gap: Gap) -> Behaviour[None]:
        """From cell here onto a frontier's target and on into it, then B-Theta* on a grid
        laid there: what lies beyond is unknown, obstacle (the bump explains the frontier)
        or floor (the cover sweeps it). The way there runs over swept floor to the centre
        nearest the target whose disc lies in swept floor, else along a followed boundary
        (its band is no wider than the disc)."""
        robot = self.planner.robot
        approach = _approach(robot.swept, robot.params.radius, gap.target)
        # Frontiers are few and their floor may be a room: worth a way round anything.
        way = None if approach is None else margin_way(
            robot.swept, robot.params.radius, robot.m.centre(here), np.asarray([approach]),
            whole=True)
        routes = [WayIn(*way)] if way is not None else self._loop_routes(here, gap)
        if not routes:
            # Nothing to drive: the way home from the last patch waits for the next one.
            return
        # Found before the drive home, which only sweeps more: still a way over swept floor.
        yield from self._go_home()
        robot.stats.frontier_visits += 1
        route = routes[0]
        arrived = yield from follow_route(robot, route.points, "backtracking", route.side)
        if arrived:
            yield from robot.drive_to(gap.target, "boustrophedon")
            yield from self._cover_on_new_grid()
        self._queue_home(here, route, arrived, self._tolerant_follow)

    def _budget(self, gaps: Iterable[Gap]) -> float:
        """The most travel (metres) the patches are worth."""
        d = self.planner.robot.m.cell_size
        return GAP_TRIP_DIAMETERS_PER_CELL * d * sum(gap.cells for gap in gaps)

    def _visit(self, here: Cell, gap: Gap) -> Behaviour[None]:
        """From cell here (its centre), sweep one patch and come back. A small one near
        here is driven onto from here, else along a followed boundary. A large one is
        entered along followed boundaries, nearest ways in first, else from here."""
        yield from self._go_home()
        robot = self.planner.robot
        near = self._near(here, gap)
        large = gap.cells >= LARGE_GAP_CELLS
        if near and not large:
            robot.stats.gap_visits += 1
            obs = yield from robot.drive_to(gap.target, "boustrophedon")
            yield from self.planner.mover.return_to(robot.m.centre(here), robot.xy,
                                                    "boustrophedon")
            if isinstance(obs, Bumped) and self._swept_share(gap) < SWEPT_ALREADY:
                yield from self._margin_visit(here, gap)
            return
        spent = 0.0
        routes = self._loop_routes(here, gap)
        if large:
            way = margin_way(robot.swept, robot.params.radius, robot.m.centre(here), gap.points)
            routes = [WayIn(*way), *routes] if way is not None else routes
        for route in routes[:LARGE_GAP_TRIES if large else 1]:
            spent += 2.0 * route.length
            if spent > self._budget([gap]):
                break
            robot.stats.gap_visits += 1
            # Reach the patch over swept floor (so free) and drive onto it; come back the
            # same way. Where the way bumps (odometry drifts), the patch may lie at hand
            # (paper-300-02: the whole south of the map is covered from there); where it
            # does not (two-rooms: a door jamb, the room beyond), a whole room is worth
            # getting past the bump (route_follow.py) and trying again from further on.
            start = robot.xy
            obs = yield from robot.follow(route.points, "backtracking")
            arrived = not isinstance(obs, Bumped)
            entered = yield from self._enter(gap, large, drive_first=False)
            if large and not entered and isinstance(obs, Bumped):
                rest = rest_after(start, route.points, obs.travelled)
                arrived = yield from follow_route(robot, rest, "backtracking", route.side)
                entered = yield from self._enter(gap, large, drive_first=False)
            self._queue_home(here, route, arrived,
                             self._tolerant_follow if large else self._plain_follow)
            if entered:
                return
            yield from self._go_home()
        if near and large:
            robot.stats.gap_visits += 1
            yield from self._enter(gap, large, drive_first=True)
            self._home.append(partial(self._return_to, robot.m.centre(here)))

    def _margin_visit(self, here: Cell, gap: Gap) -> Behaviour[None]:
        """A small patch the straight drive bumped on the way to (an obstacle between it and
        the anchor cell, e.g. a box the patch lies behind): in by the way over swept floor
        with the most margin, onto the patch; the way back (the same way) is left for the next
        patch, as a large patch's is."""
        robot = self.planner.robot
        home = robot.m.centre(here)
        way = margin_way(robot.swept, robot.params.radius, home, gap.points)
        if way is None or 2.0 * way[0] > self._budget([gap]):
            return
        robot.stats.gap_visits += 1
        route = WayIn(*way)
        arrived = yield from follow_route(robot, route.points, "backtracking")
        if arrived:
            yield from robot.drive_to(gap.target, "boustrophedon")
        self._queue_home(here, route, arrived, self._tolerant_follow)

    def _queue_home(self, here: Cell, route: WayIn, arrived: bool,
                    drive: Callable[[WayIn], Behaviour[bool]]) -> None:
        """Leave the way back from a patch for the next one: to the way's end, then the
        way reversed to here's centre (driven by drive); lost on the way, back onto M
        along the trail it left."""
        if arrived:
            self._home.append(partial(self._return_to, route.points[-1]))
            self._home.append(partial(drive, route.back(self.planner.robot.m.centre(here))))
        else:
            self._home.append(partial(self._recentre_on, here))

    def _plain_follow(self, route: WayIn) -> Behaviour[bool]:
        """Along the way, stopping where it bumps (True: the robot is near enough)."""
        yield from self.planner.robot.follow(route.points, "backtracking")
        return True

    def _tolerant_follow(self, route: WayIn) -> Behaviour[bool]:
        """Along the way, past its bumps (route_follow.py); True when it got to the end."""
        return (yield from follow_route(self.planner.robot, route.points, "backtracking",
                                        route.side))

    def _home_over_swept(self, here: Cell) -> Behaviour[Cell]:
        """When neither the way home nor recentre got the robot back onto M (a way home
        through a passage it bumps in, both ways round): over swept floor, by the way with
        the most margin, to the nearest covered cell such a way reaches. `here` when the
        robot stands on it already or no such way gets it there."""
        robot = self.planner.robot
        m = robot.m
        if math.dist(robot.xy, m.centre(here)) <= 1e-6:
            return here
        x, y = robot.xy
        near = sorted(m.covered, key=lambda c: math.dist(m.centre(c), (x, y)))
        for cell in near[:HOME_TRIES]:
            found = margin_way(robot.swept, robot.params.radius, robot.xy,
                               np.asarray([m.centre(cell)]))
            if found is None:
                continue
            yield from follow_route(robot, found[1], "backtracking")
            obs = yield from robot.drive_to(m.centre(cell), "backtracking")
            if not isinstance(obs, Bumped) and math.dist(robot.xy, m.centre(cell)) <= 1e-6:
                return cell
        return here

    def _recentre_on(self, here: Cell) -> Behaviour[None]:
        yield from self.planner.recentre(here)

    def _return_to(self, point: tuple[float, float]) -> Behaviour[bool]:
        """Back to point from where the robot is (by where it is, when the line bumps)."""
        robot = self.planner.robot
        return (yield from self.planner.mover.return_to(point, robot.xy, "boustrophedon"))

    def _enter(self, gap: Gap, large: bool, drive_first: bool) -> Behaviour[bool]:
        """Drive onto a small patch. Cover a large one on a grid of its own, laid where the
        robot stands (drive_first: after driving onto the patch); if that swept less than
        ENTERED_SHARE of it (the robot stood in a passage too narrow to start lanes in),
        drive onto the patch and try once more from there. False when nothing got in."""
        robot = self.planner.robot
        if not large:
            yield from robot.drive_to(gap.target, "boustrophedon")
            return True
        before = self._swept_share(gap)
        tries = (True,) if drive_first else (False, True)
        for drive in tries:
            if drive:
                yield from robot.drive_to(gap.target, "boustrophedon")
            yield from self._cover_on_new_grid()
            if self._swept_share(gap) - before >= ENTERED_SHARE:
                return True
            yield from self._go_home()
        return False

    def _swept_share(self, gap: Gap) -> float:
        """The fraction of the patch's raster points swept by now."""
        swept = self.planner.robot.swept
        rows, cols = swept.indices(gap.points[:, 0], gap.points[:, 1])
        return float(np.mean(swept.grid[rows, cols])) if len(rows) else 1.0

    def _loop_routes(self, here: Cell, gap: Gap) -> list[WayIn]:
        """Ways from cell here into the gap along followed boundaries, shortest first (one
        per boundary): from the vertex nearest the cell to the first vertex (either way
        round) about as near the gap as the path comes, the shorter way."""
        robot = self.planner.robot
        start = robot.m.centre(here)
        if len(gap.points) == 0:
            return []
        routes: list[WayIn] = []
        walks: list[tuple[list[tuple[float, float]], BoundaryMode | None]] = [*robot.loops]
        walks += [(points, None) for points in robot.boundary_paths]
        gap_tree = cKDTree(gap.points)
        gap_box = box(gap.points)
        size = robot.m.cell_size
        for points, mode in walks:
            pts = self._memo.array(points)
            path_box = self._memo.box(points)
            # (Farther than a cell from the path's box, or the gap's box farther than that
            # from it, is farther than a cell from every vertex: the tests below fail.)
            if box_gap(path_box, (start[0], start[1], start[0], start[1])) > size + BOX_SLACK \
                    or box_gap(path_box, gap_box) > size + BOX_SLACK:
                continue
            to_cell = np.hypot(pts[:, 0] - start[0], pts[:, 1] - start[1])
            u = int(np.argmin(to_cell))
            if to_cell[u] > robot.m.cell_size:
                continue
            # Vertices farther than a cell from the gap count as infinitely far: only the
            # nearer ones are read below (the least distance, and which are near).
            to_gap = gap_tree.query(pts, k=1, distance_upper_bound=size + BOX_SLACK)[0]
            if float(np.min(to_gap)) > robot.m.cell_size:
                continue
            # The way in ends at the first vertex, either way round, that is about as close
            # to the patch as the path gets (or within ROUTE_ARRIVE_CELLS of it).
            near = to_gap <= max(float(np.min(to_gap)), ROUTE_ARRIVE_CELLS * robot.m.cell_size)
            best: WayIn | None = None
            for step in (1, -1):
                count = until_count(near, u, step, mode is not None)
                if not count:
                    continue
                way = run_of(points, u, step, count)
                # way_length(start, way), its sum in the same order, from the path's own
                # segment lengths.
                length = sum([math.dist(start, way[0]),
                              *run_of(self._memo.segments(points), u if step == 1 else u - 1, step,
                                    count - 1)])
                if best is None or length < best.length:
                    # Backwards round a loop the obstacle is on the other side.
                    best = WayIn(length, list(way), mode if step == 1 or mode is None
                                 else other_side(mode))
            if best is not None:
                routes.append(best)
        # Only a way in that wanders (much longer than the straight line to its end) can be
        # shortened much; the search over swept floor costs tens of milliseconds.
        longest = max((r.length for r in routes
                       if r.length > DETOUR_RATIO * math.dist(start, r.points[-1])), default=0.0)
        if longest > 0.0:
            # Onto each route over floor already swept, as late as pays off (a way over
            # the mask longer than the longest route cannot pay off: search no further).
            found = self._reach_over_swept(start, longest)
            routes = [WayIn(*self._shortcut(found, start, r.points), r.side) for r in routes]
        routes.sort(key=lambda r: r.length)
        return routes

    def _reach_over_swept(self, start: tuple[float, float], within: float) -> Reach | None:
        """reach over strict_mask(swept, radius, start, within): a recent search again
        when it was from the same point over the same mask (a patch's visits often start
        from one cell, and the mask holds all the swept floor of the building however far
        the box beyond it reaches)."""
        robot = self.planner.robot
        swept = robot.swept
        mask = strict_mask(swept, robot.params.radius, start, within)
        key = (start, swept.x0, swept.y0, swept.cell)
        for known_key, known_mask, known in self._searches:
            if known_key == key and np.array_equal(known_mask, mask):
                return known
        found = reach(swept, mask, start)
        self._searches = [(key, mask, found), *self._searches[:SEARCHES_KEPT - 1]]
        return found

    def _shortcut(self, found: Reach | None, start: tuple[float, float],
                  route: list[tuple[float, float]]) -> tuple[float, list[tuple[float, float]]]:
        """shortcut(found, start, route), a recent answer again for the same search, start
        and route (a search kept by _reach_over_swept is asked for the same ways in)."""
        for known_found, known_start, known_route, known in self._shortcuts:
            if known_found is found and known_start == start and known_route == route:
                return known[0], list(known[1])
        answer = shortcut(found, start, route)
        self._shortcuts = [(found, start, list(route), (answer[0], list(answer[1]))),
                           *self._shortcuts[:SHORTCUTS_KEPT - 1]]
        return answer

    def _cover_on_new_grid(self) -> Behaviour[None]:
        """B-Theta* on a grid anchored where the robot is, the floor already swept counting
        as covered; back to that anchor at the end. The anchor is the nearest raster corner
        (SweptMap.corner_near) the robot can drive to: where a drive onto a patch ends, on a
        raster centre, the grid's lanes would leave a strip the raster counts unswept
        between each pair, and a second cover would sweep the whole region again
        (paper-400-03: 1483 d instead of 977)."""
        robot = self.planner.robot
        old = robot.m
        swept = robot.swept
        origin = swept.corner_near(*robot.xy)
        if isinstance((yield from robot.drive_to(origin, "boustrophedon")), Bumped):
            origin = robot.xy
        new = ModelM(old.cell_size, origin=origin, prior=lambda c, h: swept.square_swept(
            c[0], c[1], h) and swept.disc_swept(c[0], c[1], h))
        robot.m = new
        try:
            for points, mode in robot.loops:
                if self.planner.params.loop_cells:
                    mark_obstacle_cells(robot, points, mode)
            new.add((0, 0))
            robot.stats.regions += 1
            robot.stats.starting_points.append(robot.xy)
            end = yield from boustrophedon(robot, self.planner.mover, (0, 0))
            end = yield from self.planner.cover(end)
        finally:
            robot.m = old
        self._home.append(partial(self._back_to_origin, new, end))

    def _back_to_origin(self, new: ModelM, end: Cell) -> Behaviour[None]:
        """From the end of a cover on a grid of its own back to where it was laid."""
        robot = self.planner.robot
        old = robot.m
        robot.m = new
        try:
            if end != (0, 0):
                home = self.planner.search(end, [(0, 0)])
                if home is not None:
                    yield from self.planner.backtrack(end, home)
            yield from robot.drive_to(new.centre((0, 0)), "backtracking")
        finally:
            robot.m = old

    def _anchor(self, gap: Gap, reach: list[Cell], tree: cKDTree | None
                ) -> tuple[Cell, Gap] | None:
        """The reachable covered cell nearest to the gap (within GAP_ANCHOR_CELLS cells of
        it), and the gap aimed at its point nearest to that cell."""
        m = self.planner.robot.m
        if tree is None or len(gap.points) == 0:
            return None
        limit = GAP_ANCHOR_CELLS * m.cell_size
        # Most gaps lie beyond the limit of every cell: seen from the boxes, or from the
        # gap's side (the same distances; the cells' tree is built already) when the gap
        # has fewer points than there are cells.
        if box_gap(self._memo.cells_box(tree), box(gap.points)) > limit + BOX_SLACK:
            return None
        if len(gap.points) <= tree.n:
            nearest = tree.query(gap.points, k=1,
                                 distance_upper_bound=limit + 2 * BOX_SLACK)[0]
            if float(np.min(nearest)) > limit + BOX_SLACK:
                return None
        # Only a cell within the limit of the gap's box can be the nearest within the
        # limit: the others are left out (in order, so the first nearest stays first).
        x0, y0, x1, y1 = box(gap.points)
        cells = tree.data
        near = np.flatnonzero(np.maximum.reduce([x0 - cells[:, 0], cells[:, 0] - x1,
                                                 y0 - cells[:, 1], cells[:, 1] - y1])
                              <= limit + BOX_SLACK)
        if near.size == 0:
            return None
        gap_tree = self._memo.gap_tree(gap.points)
        dist, idx = gap_tree.query(cells[near], k=1)
        first = int(np.argmin(dist))
        if dist[first] > limit:
            return None
        k = int(near[first])
        point = (float(gap.points[idx[first], 0]), float(gap.points[idx[first], 1]))
        return reach[k], Gap(point, gap.cells, gap.points)

    def _near(self, cell: Cell, gap: Gap) -> bool:
        """Whether the gap has a point within GAP_ANCHOR_CELLS cells of the cell."""
        m = self.planner.robot.m
        if len(gap.points) == 0:
            return False
        c = np.asarray(m.centre(cell))
        return bool(np.min(np.hypot(*(gap.points - c).T)) <= GAP_ANCHOR_CELLS * m.cell_size)

    def _loop_anchor(self, gap: Gap, reach: list[Cell], tree: cKDTree | None
                     ) -> tuple[Cell, Gap] | None:
        """A reachable covered cell next to a boundary loop that also passes the gap: the
        region behind a passage M's grid could not enter is reached along that loop."""
        robot = self.planner.robot
        size = robot.m.cell_size
        if tree is None or len(gap.points) == 0:
            return None
        gap_box = box(gap.points)
        for points in robot.boundary_paths:
            if box_gap(self._memo.box(points), gap_box) > size + BOX_SLACK:
                # No vertex within a cell of the gap (the test below fails).
                continue
            to_path = self._memo.tree(points).query(gap.points, k=1, distance_upper_bound=size)[0]
            k = int(np.argmin(to_path))
            if to_path[k] > size:
                continue
            to_cell, cell = self._memo.nearest_cell(points, tree, size)
            if to_cell > size:
                continue
            point = (float(gap.points[k, 0]), float(gap.points[k, 1]))
            return reach[cell], Gap(point, gap.cells, gap.points)
        return None


def _approach(swept: SweptMap, radius: float, target: tuple[float, float]
              ) -> tuple[float, float] | None:
    """The raster centre nearest target whose disc lies in swept floor (a cell to spare):
    where the robot can stand to drive onto the target (within APPROACH_DIAMETERS)."""
    mask = strict_mask(swept, radius, target, APPROACH_DIAMETERS * 2.0 * radius)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return None
    points = swept.centres(rows, cols)
    k = int(np.argmin(np.hypot(points[:, 0] - target[0], points[:, 1] - target[1])))
    return (float(points[k, 0]), float(points[k, 1]))


def _reachable(model: ModelM, start: Cell) -> set[Cell]:
    """The cells of M 8-connected to start through M (start itself included)."""
    cells = np.asarray([start, *model.covered], dtype=np.int64)
    lo = cells.min(axis=0)
    shape = cells.max(axis=0) - lo + 1
    grid = np.zeros((int(shape[0]), int(shape[1])), dtype=bool)
    grid[cells[:, 0] - lo[0], cells[:, 1] - lo[1]] = True
    labels, _ = ndimage.label(grid, structure=np.ones((3, 3), dtype=bool))
    ii, jj = np.nonzero(labels == labels[start[0] - lo[0], start[1] - lo[1]])
    return set(zip((ii + lo[0]).tolist(), (jj + lo[1]).tolist(), strict=True))
