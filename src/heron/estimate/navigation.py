"""Navigation on the scene's reachable floor grid.

Paths are shortest any-angle paths: Dijkstra on the 8-connected 0.25 m grid, then
pulled straight wherever the straight segment stays over reachable floor. Time
follows a trapezoid velocity profile, plus turning in place and a fixed overhead.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from heron.agents import BaseSpec
from heron.errors import SceneError
from heron.scene import Scene

GRID_STEP = 0.25

#: The farthest an object, or the agents' start, may lie from the walkable floor (m): the
#: 30 AI2-THOR kitchens reach 4.8 (a cabinet in FloorPlan19); farther is a scene error,
#: not a free carry or walk.
OFF_GRID_LIMIT = 6.0


def trapezoid_time(distance: float, v_max: float, accel: float) -> float:
    """Seconds to cover `distance` from rest to rest with speed and acceleration limits."""
    if distance <= 0:
        return 0.0
    if distance < v_max * v_max / accel:
        return 2.0 * math.sqrt(distance / accel)
    return v_max / accel + distance / v_max


def navigation_time(base: BaseSpec, distance: float, rotation_deg: float) -> float:
    """Drive + turn + overhead; zero when the agent neither moves nor turns."""
    if distance <= 1e-9 and rotation_deg <= 1e-9:
        return 0.0
    drive = trapezoid_time(distance, base.max_linear_velocity, base.linear_acceleration)
    return drive + rotation_deg / base.max_angular_velocity + base.navigation_overhead


def _wrap_deg(angle: float) -> float:
    return abs((angle + 180.0) % 360.0 - 180.0)


def _heading(a: np.ndarray, b: np.ndarray) -> float | None:
    d = b - a
    if float(np.hypot(d[0], d[1])) < 1e-9:
        return None
    return math.degrees(math.atan2(d[1], d[0]))


class NavGrid:
    """The reachable grid of one scene, restricted to the part the agents start in."""

    def __init__(self, scene: Scene) -> None:
        pts = np.array([(p.x, p.z) for p in scene.reachable_positions], dtype=float)
        if len(pts) == 0:
            raise SceneError(
                f"scene {scene.name} has no reachable_positions (AI2-THOR's 0.25 m floor grid, from "
                "GetReachablePositions): HERON needs them to time walking and check reach; add them"
            )
        tree = cKDTree(pts)
        pairs = tree.query_pairs(GRID_STEP * math.sqrt(2) + 1e-6, output_type="ndarray")
        rows, cols, weights = [], [], []
        occupied = {(round(x / GRID_STEP), round(z / GRID_STEP)) for x, z in pts}
        for i, j in pairs:
            d = pts[j] - pts[i]
            if abs(d[0]) > 1e-6 and abs(d[1]) > 1e-6:  # diagonal: no corner cutting
                ci = (round(pts[i][0] / GRID_STEP), round(pts[i][1] / GRID_STEP))
                cj = (round(pts[j][0] / GRID_STEP), round(pts[j][1] / GRID_STEP))
                if (cj[0], ci[1]) not in occupied or (ci[0], cj[1]) not in occupied:
                    continue
            w = float(np.hypot(*d))
            rows += [i, j]
            cols += [j, i]
            weights += [w, w]
        n = len(pts)
        graph = coo_matrix((weights, (rows, cols)), shape=(n, n)).tocsr()
        _, labels = connected_components(graph, directed=False)
        start_dist, start_idx = tree.query([scene.agent_start.x, scene.agent_start.z])
        start_idx = int(start_idx)
        if start_dist > OFF_GRID_LIMIT:
            a = scene.agent_start
            raise SceneError(
                f"agent_start ({a.x:g}, {a.z:g}) in scene {scene.name} is {start_dist:.1f} m from the "
                f"nearest reachable floor point (at most {OFF_GRID_LIMIT:g} m, as for objects): "
                "check agent_start and the scene's reachable_positions"
            )
        keep = np.flatnonzero(labels == labels[start_idx])
        self.points = pts[keep]
        self.disconnected = len(keep) < n
        self._tree = cKDTree(self.points)
        remap = -np.ones(n, dtype=int)
        remap[keep] = np.arange(len(keep))
        sub = graph[keep][:, keep]
        self._graph = sub
        self._pred: dict[int, np.ndarray] = {}
        self._legs: dict[tuple, tuple[float, float]] = {}
        self.start_index = int(remap[start_idx])

    def nearest(self, x: float, z: float) -> tuple[int, float]:
        """Index of the grid point nearest (x, z) and its floor distance."""
        dist, idx = self._tree.query([x, z])
        return int(idx), float(dist)

    def _predecessors(self, source: int) -> np.ndarray:
        if source not in self._pred:
            _, pred = dijkstra(self._graph, indices=source, return_predecessors=True)
            self._pred[source] = pred
        return self._pred[source]

    def _grid_path(self, a: int, b: int) -> list[int]:
        pred = self._predecessors(a)
        path = [b]
        while path[-1] != a:
            p = int(pred[path[-1]])
            if p < 0:
                return [a, b]
            path.append(p)
        return path[::-1]

    def _clear(self, p: np.ndarray, q: np.ndarray) -> bool:
        length = float(np.hypot(*(q - p)))
        samples = max(2, math.ceil(length / 0.05) + 1)
        line = p + np.linspace(0.0, 1.0, samples)[:, None] * (q - p)
        dist, _ = self._tree.query(line)
        return bool(np.all(dist <= GRID_STEP * 0.75))

    def path(self, a: int, b: int) -> np.ndarray:
        """Waypoints of the pulled-straight shortest path from grid point a to b."""
        idx = self._grid_path(a, b)
        pts = self.points[idx]
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self._clear(pts[i], pts[j]):
                j -= 1
            out.append(pts[j])
            i = j
        return np.array(out)

    def leg(
        self,
        a: int,
        b: int,
        face_from: tuple[float, float] | None,
        face_to: tuple[float, float] | None,
    ) -> tuple[float, float]:
        """(distance m, rotation deg) from grid point a to b.

        The agent starts facing `face_from` (the object it just worked on) and ends
        facing `face_to`; it turns in place at each corner of the path. Memoised: the
        estimator asks for the same legs for every agent and every re-estimate.
        """
        key = (a, b, face_from, face_to)
        if key not in self._legs:
            self._legs[key] = self._leg(a, b, face_from, face_to)
        return self._legs[key]

    def _leg(
        self,
        a: int,
        b: int,
        face_from: tuple[float, float] | None,
        face_to: tuple[float, float] | None,
    ) -> tuple[float, float]:
        pts = self.path(a, b) if a != b else self.points[[a]]
        headings: list[float] = []
        if face_from is not None:
            h = _heading(self.points[a], np.array(face_from))
            if h is not None:
                headings.append(h)
        for p, q in itertools.pairwise(pts):
            h = _heading(p, q)
            if h is not None:
                headings.append(h)
        if face_to is not None:
            h = _heading(self.points[b], np.array(face_to))
            if h is not None:
                headings.append(h)
        distance = float(sum(np.hypot(*(q - p)) for p, q in itertools.pairwise(pts)))
        rotation = sum(_wrap_deg(h2 - h1) for h1, h2 in itertools.pairwise(headings))
        return distance, rotation


#: Grids of recently seen floors (a benchmark worker builds the same kitchens again and again).
_GRIDS: OrderedDict[bytes, NavGrid] = OrderedDict()
_GRID_CACHE_SIZE = 16


def nav_grid(scene: Scene) -> NavGrid:
    """The NavGrid of `scene`'s floor, shared by every estimate of an identical floor.

    Keyed by the reachable points and the agents' start, the only inputs of a grid, so
    two scenes with the same floor share one and an edited floor gets its own.
    """
    start = scene.agent_start
    key = np.array(
        [(p.x, p.z) for p in scene.reachable_positions] + [(start.x, start.z)], dtype=float
    ).tobytes()
    grid = _GRIDS.get(key)
    if grid is None:
        grid = _GRIDS[key] = NavGrid(scene)
        while len(_GRIDS) > _GRID_CACHE_SIZE:
            _GRIDS.popitem(last=False)
    _GRIDS.move_to_end(key)
    return grid
