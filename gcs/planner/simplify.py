"""Path simplification after RRT* (OMPL's PathSimplifier): vertex reduction and random shortcuts.

Every change replaces a stretch of the path by one straight segment that the motion validator accepts,
so the path stays free and, by the triangle inequality, never gets longer.
"""

import numpy as np

from gcs.planner.validity import MotionValidator

_MIN_GAIN_M = 1e-9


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
