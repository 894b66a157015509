"""Geometry of the robot's recorded paths for the gap sweep, computed once per path: its
array, k-d tree, bounding box and segment lengths (the robot keeps the lists, so a path is
known by its id), and the box arithmetic that lets a search leave out a path or a set of
cells that cannot come near."""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
from scipy.spatial import cKDTree

_T = TypeVar("_T")

# Gaps whose k-d trees are kept (the largest patches are found again on every pass).
GAP_TREES_KEPT = 8


class PathMemo:
    """Per-path arrays, trees, boxes and segment lengths, and the nearest reachable cell of
    each path for the tree of reachable cells it was found in."""

    def __init__(self) -> None:
        self._arrays: dict[int, np.ndarray] = {}
        self._trees: dict[int, cKDTree] = {}
        self._boxes: dict[int, tuple[float, float, float, float]] = {}
        self._lengths: dict[int, list[float]] = {}
        # nearest_cell's answers for the tree of reachable cells they were found in.
        self._cells_tree: cKDTree | None = None
        self._cells_bounds = (0.0, 0.0, 0.0, 0.0)
        self._nearest: dict[tuple[int, float], tuple[float, int]] = {}
        self._gap_trees: list[tuple[tuple[tuple[int, ...], int], np.ndarray, cKDTree]] = []

    def tree(self, points: list[tuple[float, float]]) -> cKDTree:
        """A boundary path's k-d tree, built once."""
        known = self._trees.get(id(points))
        if known is None:
            known = cKDTree(self.array(points))
            self._trees[id(points)] = known
        return known

    def array(self, points: list[tuple[float, float]]) -> np.ndarray:
        """A boundary path as an array, converted once (the robot keeps the lists)."""
        known = self._arrays.get(id(points))
        if known is None:
            known = np.asarray(points, dtype=float)
            self._arrays[id(points)] = known
        return known

    def box(self, points: list[tuple[float, float]]) -> tuple[float, float, float, float]:
        """A boundary path's bounding box, found once."""
        known = self._boxes.get(id(points))
        if known is None:
            known = box(self.array(points))
            self._boxes[id(points)] = known
        return known

    def segments(self, points: list[tuple[float, float]]) -> list[float]:
        """A boundary path's segment lengths, math.dist(points[i], points[i + 1]) (the
        last to the first point at the end), found once."""
        known = self._lengths.get(id(points))
        if known is None:
            known = [math.dist(a, b) for a, b in zip(points, [*points[1:], *points[:1]],
                                                    strict=True)]
            self._lengths[id(points)] = known
        return known

    def cells_box(self, tree: cKDTree) -> tuple[float, float, float, float]:
        """The bounding box of the reachable cells' centres in tree (kept with the tree)."""
        if tree is not self._cells_tree:
            self._cells_tree = tree
            self._nearest = {}
            self._cells_bounds = box(tree.data)
        return self._cells_bounds

    def gap_tree(self, points: np.ndarray) -> cKDTree:
        """A k-d tree of a gap's points; the last few are kept, since a patch is found
        again (the same points) on each pass until it is visited."""
        key = (points.shape, hash(points.tobytes()))
        for known_key, known_points, known in self._gap_trees:
            if known_key == key and np.array_equal(known_points, points):
                return known
        tree = cKDTree(points)
        self._gap_trees = [(key, points.copy(), tree), *self._gap_trees[:GAP_TREES_KEPT - 1]]
        return tree

    def nearest_cell(self, points: list[tuple[float, float]], tree: cKDTree, size: float
                      ) -> tuple[float, int]:
        """The distance from the path's first vertex nearest to a cell of tree (within
        size) to that cell, and the cell's index in the tree: kept while the tree is the
        same (one pass over the gaps asks it for each)."""
        self.cells_box(tree)
        known = self._nearest.get((id(points), size))
        if known is None:
            to_cell, cell_idx = tree.query(self.array(points), k=1, distance_upper_bound=size)
            u = int(np.argmin(to_cell))
            known = (float(to_cell[u]), int(cell_idx[u]))
            self._nearest[(id(points), size)] = known
        return known


def until(points: list[tuple[float, float]], near: np.ndarray, start: int, way: int,
           cyclic: bool) -> list[tuple[float, float]]:
    """The path's vertices from start, going way (+1 or -1), up to the first near one (all
    of them to the path's end when none is; an open path does not wrap round)."""
    return run_of(points, start, way, until_count(near, start, way, cyclic))


def until_count(near: np.ndarray, start: int, way: int, cyclic: bool) -> int:
    """How many vertices `until` takes (0: none, an open path ran off its end)."""
    n = len(near)
    if cyclic:
        hits = np.flatnonzero(near[(start + way * np.arange(n)) % n])
        return int(hits[0]) + 1 if hits.size else n
    hits = np.flatnonzero(near[start:] if way == 1 else near[start::-1])
    return int(hits[0]) + 1 if hits.size else 0


def run_of(items: list[_T], start: int, way: int, count: int) -> list[_T]:
    """count items from start (its index taken round the list), going way (+1 or -1)."""
    n = len(items)
    if count <= 0:
        return []
    start %= n
    if way == 1:
        if start + count <= n:
            return items[start:start + count]
        return items[start:] + items[:start + count - n]
    if count <= start + 1:
        return items[start - count + 1:start + 1][::-1]
    return items[start::-1] + items[n - (count - start - 1):][::-1]


def box(points: np.ndarray) -> tuple[float, float, float, float]:
    """The bounding box (x min, y min, x max, y max) of points (rows x, y)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def box_gap(a: tuple[float, float, float, float], b: tuple[float, float, float, float]
             ) -> float:
    """The larger of the x and y gaps between two boxes (0 where they overlap): no point
    of one lies nearer than that to a point of the other."""
    return max(a[0] - b[2], b[0] - a[2], a[1] - b[3], b[1] - a[3], 0.0)
