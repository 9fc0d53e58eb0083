"""Path simplification after RRT* (OMPL's PathSimplifier): vertex reduction, random shortcuts, pulling taut.

Every change is accepted only when the motion validator passes the new segments, so the path stays
free; shortcuts replace a stretch by a straight segment and taut-pulling moves a vertex toward its
neighbours' chord, so by the triangle inequality and convexity the path never gets longer.
"""

import numpy as np

from gcs.planner.validity import MotionValidator

_MIN_GAIN_M = 1e-9
_ALL_AXES = np.array([1.0, 1.0, 1.0])
_VERTICAL = np.array([0.0, 0.0, 1.0])
_HORIZONTAL = np.array([1.0, 1.0, 0.0])


def reduce_vertices(path_enu_m: np.ndarray, motion: MotionValidator) -> np.ndarray:
    """Greedily join each kept vertex to the farthest later vertex it can see; (k, 3) -> (k', 3)."""
    path = np.asarray(path_enu_m, dtype=float)
    kept = [0]
    while kept[-1] < len(path) - 1:
        here = kept[-1]
        later = np.arange(here + 1, len(path))
        visible = motion.check_motions(path[here], path[later])
        visible[0] = True  # the path's own edge, free by construction
        kept.append(int(later[np.flatnonzero(visible)[-1]]))
    return path[kept].copy()


def shortcut(
    path_enu_m: np.ndarray,
    motion: MotionValidator,
    rng: np.random.Generator,
    iterations: int,
    continuous: bool,
) -> np.ndarray:
    """Try `iterations` random shortcuts; between vertices (the seed code's) or anywhere along the path."""
    path = np.asarray(path_enu_m, dtype=float).copy()
    for _ in range(iterations):
        if len(path) < 3:
            break
        candidate = _continuous_shortcut(path, rng) if continuous else _vertex_shortcut(path, rng)
        if candidate is None:
            continue
        first, last, replacement = candidate
        removed_m = _length_m(np.vstack([replacement[:1], path[first + 1 : last + 1], replacement[-1:]]))
        if _length_m(replacement) < removed_m - _MIN_GAIN_M and motion.check_motion(replacement[0], replacement[-1]):
            path = np.vstack([path[: first + 1], replacement, path[last + 1 :]])
            path = _drop_repeats(path)
    return path


def _vertex_shortcut(path: np.ndarray, rng: np.random.Generator) -> tuple[int, int, np.ndarray] | None:
    """Join vertices i < j - 1: keep path[:i+1] and path[j:]."""
    i, j = sorted(int(v) for v in rng.choice(len(path), size=2, replace=False))
    if j - i < 2:
        return None
    return i - 1, j, path[[i, j]]  # replacement starts at vertex i, so keep only up to i-1 before it


def _continuous_shortcut(path: np.ndarray, rng: np.random.Generator) -> tuple[int, int, np.ndarray] | None:
    """Join two random points on different segments: keep the path up to segment a's start and from segment b's end."""
    cumulative_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    s1, s2 = np.sort(rng.uniform(0.0, cumulative_m[-1], size=2))
    a = min(int(np.searchsorted(cumulative_m, s1, side="right")) - 1, len(path) - 2)
    b = min(int(np.searchsorted(cumulative_m, s2, side="right")) - 1, len(path) - 2)
    if a == b:
        return None
    p1 = _point_on_segment(path, cumulative_m, a, s1)
    p2 = _point_on_segment(path, cumulative_m, b, s2)
    return a, b, np.vstack([p1, p2])


def _point_on_segment(path: np.ndarray, cumulative_m: np.ndarray, segment: int, s_m: float) -> np.ndarray:
    length_m = cumulative_m[segment + 1] - cumulative_m[segment]
    fraction = 0.0 if length_m == 0.0 else (s_m - cumulative_m[segment]) / length_m
    return path[segment] + fraction * (path[segment + 1] - path[segment])


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-9])
    return path[keep]


def _length_m(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def tighten(path_enu_m: np.ndarray, motion: MotionValidator, rounds: int, halvings: int = 6) -> np.ndarray:
    """Pull the path taut: move every interior vertex toward the segment joining its neighbours while free.

    The length of a vertex's two segments is convex in the vertex and smallest on that segment, so a
    move toward it never lengthens the path. Vertices of one parity move together (their neighbours,
    of the other parity, stay put), so each trial is one batch check. A move is tried at fractions
    1, 1/2, ... 1/2^halvings of the way to the closest point of the segment.
    """
    path = np.asarray(path_enu_m, dtype=float).copy()
    for _ in range(rounds):
        for parity in (1, 2):
            index = np.arange(parity, len(path) - 1, 2)
            if len(index):
                _move_toward_chords(path, index, motion, halvings)
    return _drop_repeats(path)


def _move_toward_chords(path: np.ndarray, index: np.ndarray, motion: MotionValidator, halvings: int) -> None:
    """Move path[index] in place toward the closest points of their neighbours' chords, as far as stays free.

    A vertex whose whole move is blocked then tries its vertical part alone and its horizontal part
    alone: most map obstacles are upright boxes, so this slides it along a wall or under a canopy.
    """
    before, after = path[index - 1], path[index + 1]
    delta = _closest_on_segments(path[index], before, after) - path[index]
    pending = np.linalg.norm(delta, axis=1) > 1e-9
    for mask, tries in ((_ALL_AXES, halvings + 1), (_VERTICAL, 3), (_HORIZONTAL, 3)):
        fraction = 1.0
        for _ in range(tries):
            trial = np.flatnonzero(pending)
            if len(trial) == 0:
                return
            candidate = path[index[trial]] + fraction * delta[trial] * mask
            free = motion.check_motions(before[trial], candidate) & motion.check_motions(candidate, after[trial])
            path[index[trial[free]]] = candidate[free]
            pending[trial[free]] = False
            fraction *= 0.5


def _closest_on_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each row, the point of segment a-b closest to `points` (N, 3)."""
    ab = b - a
    denominator = np.einsum("ij,ij->i", ab, ab)
    t = np.divide(np.einsum("ij,ij->i", points - a, ab), denominator, out=np.zeros(len(a)), where=denominator > 0.0)
    return a + np.clip(t, 0.0, 1.0)[:, None] * ab
