"""A reference shortest path through the inflated world, independent of RRT*, for tools/bench_planner.py.

Method: a visibility graph over points on the inflated boxes' edges (every corner and points every
`spacing_m` along each edge, pushed out by a hair so they are free), searched with Dijkstra, then
string-pulled (each kept vertex joined to the farthest later one it sees) and refined: every vertex
slides along its box edge to the point that minimises the length of its two segments (a convex
problem per vertex, solved by golden-section search) while both stay free. Shortest paths among
boxes bend only on box edges, so with dense enough edge points this converges to the optimum in the
homotopy class the graph found. Every segment of the result is checked exactly, so it is a feasible
path and its length an upper bound on the true optimum.
"""

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from sim.world import World

_PUSH_OUT_M = 1e-4
_MAX_PAIRS = 4_000_000
_CHUNK = 200_000
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_CORNERS = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)], dtype=float)
_BOX_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


@dataclass(frozen=True, slots=True)
class ReferencePath:
    path_enu_m: np.ndarray
    length_m: float
    graph_length_m: float  # before string-pulling and refinement
    nodes: int
    edges_checked: int


def edge_points(world: World, spacing_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free points on the inflated boxes' edges and, for each, the edge (a, b) it lies on."""
    points, edge_a, edge_b = [], [], []
    for low, high in zip(world.inflated_min_m - _PUSH_OUT_M, world.inflated_max_m + _PUSH_OUT_M, strict=True):
        corners = low + _CORNERS * (high - low)
        for i, j in _BOX_EDGES:
            a, b = corners[i], corners[j]
            count = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m))
            along = np.linspace(0.0, 1.0, count + 1)[:, None]
            points.append(a + along * (b - a))
            edge_a.append(np.repeat(a[None], count + 1, axis=0))
            edge_b.append(np.repeat(b[None], count + 1, axis=0))
    if not points:
        return np.empty((0, 3)), np.empty((0, 3)), np.empty((0, 3))
    points, edge_a, edge_b = np.vstack(points), np.vstack(edge_a), np.vstack(edge_b)
    free = world.points_free(points)
    return points[free], edge_a[free], edge_b[free]


def candidate_pairs(points: np.ndarray) -> np.ndarray:
    """Index pairs (k, 2) to check: all of them when few, else those within the largest radius that keeps
    it affordable."""
    n = len(points)
    if n * (n - 1) // 2 <= _MAX_PAIRS:
        return np.array(np.triu_indices(n, k=1)).T
    tree = cKDTree(points)
    radius_m = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    while True:
        pairs = tree.query_pairs(radius_m, output_type="ndarray")
        if len(pairs) <= _MAX_PAIRS:
            return pairs
        radius_m *= 0.8 * math.sqrt(_MAX_PAIRS / len(pairs))


def shortest_reference(
    world: World, start_enu_m: np.ndarray, goal_enu_m: np.ndarray, spacing_m: float = 0.5
) -> ReferencePath | None:
    """The refined visibility-graph path from start to goal, or None when the graph does not connect them."""
    start, goal = np.asarray(start_enu_m, float), np.asarray(goal_enu_m, float)
    points, edge_a, edge_b = edge_points(world, spacing_m)
    nodes = np.vstack([start, goal, points])
    n = len(nodes)
    pairs = np.vstack([candidate_pairs(points) + 2, [[0, k] for k in range(1, n)], [[1, k] for k in range(2, n)]])
    free = np.concatenate(
        [
            world.segments_free(nodes[c[:, 0]], nodes[c[:, 1]])
            for c in np.array_split(pairs, max(1, len(pairs) // _CHUNK))
        ]
    )
    pairs = pairs[free]
    weights = np.linalg.norm(nodes[pairs[:, 0]] - nodes[pairs[:, 1]], axis=1)
    graph = coo_matrix((weights, (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    distances, predecessors = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(distances[1]):
        return None
    chain = [1]
    while chain[-1] != 0:
        chain.append(int(predecessors[chain[-1]]))
    chain = chain[::-1]
    lines = np.vstack([start, start, edge_a]), np.vstack([goal, goal, edge_b])
    path, on_a, on_b = _string_pull(world, nodes[chain], lines[0][chain], lines[1][chain])
    for _ in range(50):
        refined = _slide_along_edges(world, path, on_a, on_b)
        if _length(path) - _length(refined) < 1e-7:
            break
        path, on_a, on_b = _string_pull(world, refined, on_a, on_b)
    return ReferencePath(path, _length(path), float(distances[1]), n, len(free))


def _string_pull(world: World, path: np.ndarray, on_a: np.ndarray, on_b: np.ndarray):
    kept = [0]
    while kept[-1] < len(path) - 1:
        later = np.arange(kept[-1] + 1, len(path))
        visible = world.segments_free(np.repeat(path[kept[-1]][None], len(later), axis=0), path[later])
        visible[0] = True
        kept.append(int(later[np.flatnonzero(visible)[-1]]))
    return path[kept], on_a[kept], on_b[kept]


def _slide_along_edges(world: World, path: np.ndarray, on_a: np.ndarray, on_b: np.ndarray) -> np.ndarray:
    path = path.copy()
    for i in range(1, len(path) - 1):
        a, b, before, after = on_a[i], on_b[i], path[i - 1], path[i + 1]
        through = functools.partial(_length_through, a, b, before, after)
        low, high = 0.0, 1.0
        for _ in range(60):
            left, right = high - _GOLDEN * (high - low), low + _GOLDEN * (high - low)
            low, high = (low, right) if through(left) < through(right) else (left, high)
        candidate = a + 0.5 * (low + high) * (b - a)
        if through(0.5 * (low + high)) < float(np.linalg.norm(path[i] - before) + np.linalg.norm(after - path[i])):
            if world.segments_free(np.array([before, candidate]), np.array([candidate, after])).all():
                path[i] = candidate
    return path


def _length_through(a: np.ndarray, b: np.ndarray, before: np.ndarray, after: np.ndarray, t: float) -> float:
    """The length of before -> (the point t of the way from a to b) -> after."""
    p = a + t * (b - a)
    return float(np.linalg.norm(p - before) + np.linalg.norm(after - p))


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
