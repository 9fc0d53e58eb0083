"""Vectorised point/segment versus axis-aligned box kernels (closed boxes), ENU metres.

Each kernel takes box corners as (B, 3) arrays and works on batches, chunked so the
(points x boxes) temporaries stay near `PAIR_CHUNK` elements however large the batch. The slab test
also has a plain-float twin for one segment and one box (`segment_meets_box`), kept beside it so the
two stay one rule.
"""

from __future__ import annotations

import numpy as np

from sim.vec3 import Vec3

BoxBounds = tuple[float, float, float, float, float, float]
"""One closed box as plain floats: x0, y0, z0, x1, y1, z1."""

PAIR_CHUNK = 1 << 16
"""Points or segments times boxes handled per chunk: bounds memory and keeps temporaries in cache."""


FEW_BOXES = 16
"""Up to this many boxes, culling them by a bounding box costs less on plain floats than in numpy."""

POINTS_PER_BOX_LOOP = 32
"""points_in_any_box loops over the boxes when it has this many points per box or more."""


def _rows_per_chunk(box_count: int) -> int:
    return max(1, PAIR_CHUNK // max(1, box_count))


def _overlaps(lo_a: np.ndarray, hi_a: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """(S, B) bool: closed intervals [lo_a, hi_a] (S, 3) overlap the boxes on all three axes."""
    result = (lo_a[:, 0:1] <= highs[:, 0]) & (hi_a[:, 0:1] >= lows[:, 0])
    for axis in (1, 2):
        result &= lo_a[:, axis : axis + 1] <= highs[:, axis]
        result &= hi_a[:, axis : axis + 1] >= lows[:, axis]
    return result


def points_in_any_box(points_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """(N,) bool: each point lies in at least one closed box (on a face counts)."""
    inside = np.zeros(len(points_m), dtype=bool)
    if len(lows) == 0:
        return inside
    if len(points_m) >= POINTS_PER_BOX_LOOP * len(lows):
        return _points_in_any_box_by_box(points_m, lows, highs)
    step = _rows_per_chunk(len(lows))
    for start in range(0, len(points_m), step):
        chunk = points_m[start : start + step]
        inside[start : start + step] = _overlaps(chunk, chunk, lows, highs).any(axis=1)
    return inside


def _points_in_any_box_by_box(points_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """`points_in_any_box` one box at a time over contiguous coordinate columns: for many points and few
    boxes, faster than the (points x boxes) pairs' strided temporaries."""
    x, y, z = (np.ascontiguousarray(points_m[:, axis]) for axis in range(3))
    inside = np.zeros(len(points_m), dtype=bool)
    for (x0, y0, z0), (x1, y1, z1) in zip(lows.tolist(), highs.tolist(), strict=True):
        hit = (x >= x0) & (x <= x1)
        hit &= y >= y0
        hit &= y <= y1
        hit &= z >= z0
        hit &= z <= z1
        inside |= hit
    return inside


def segments_hit_any_box(a_m: np.ndarray, b_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """(S,) bool: segment a->b meets at least one closed box. Exact slab test, no sampling."""
    hit = np.zeros(len(a_m), dtype=bool)
    if len(lows) == 0:
        return hit
    step = _rows_per_chunk(len(lows))
    for start in range(0, len(a_m), step):
        stop = start + step
        hit[start:stop] = _segments_hit_chunk(a_m[start:stop], b_m[start:stop], lows, highs)
    return hit


def segment_hits_any_box(a_m: np.ndarray, b_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> bool:
    """One segment a->b ((3,) each) against all boxes: the batch test without the batching overhead."""
    candidates = np.flatnonzero(np.all((np.minimum(a_m, b_m) <= highs) & (np.maximum(a_m, b_m) >= lows), axis=1))
    if candidates.size == 0:
        return False
    origin = np.broadcast_to(a_m, (candidates.size, 3))
    return bool(_slab_hits(origin, b_m - origin, lows[candidates], highs[candidates]).any())


def fan_hits_any_box(origin_m: np.ndarray, ends_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """(S,) bool: segment origin -> ends[i] meets at least one closed box, for segments sharing one origin (3,).

    A planner's new node and its neighbours form such a fan within a small ball, so the boxes are culled
    once by the fan's bounding box, and the few that remain are tested against every segment at once
    ((segments x boxes) arrays without gathering the overlapping pairs: a fan is small, and numpy pays
    per call).
    """
    if len(ends_m) == 0 or len(lows) == 0:
        return np.zeros(len(ends_m), dtype=bool)
    seg_lo, seg_hi = np.minimum(ends_m, origin_m), np.maximum(ends_m, origin_m)
    near = _boxes_meeting(seg_lo.min(axis=0), seg_hi.max(axis=0), lows, highs)
    if near.size == 0:
        return np.zeros(len(ends_m), dtype=bool)
    if near.size * len(ends_m) > PAIR_CHUNK:
        return segments_hit_any_box(np.broadcast_to(origin_m, ends_m.shape), ends_m, lows[near], highs[near])
    lows, highs = lows[near], highs[near]
    overlap = ((seg_lo[:, None, :] <= highs) & (seg_hi[:, None, :] >= lows)).all(axis=2)
    return (overlap & _slab_hits(origin_m, (ends_m - origin_m)[:, None, :], lows, highs)).any(axis=1)


def _boxes_meeting(lo: np.ndarray, hi: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """Indices of the closed boxes that meet the closed box lo-hi (3,); a few boxes on plain floats."""
    if len(lows) > FEW_BOXES:
        return np.flatnonzero(((lo <= highs) & (hi >= lows)).all(axis=1))
    (x0, y0, z0), (x1, y1, z1) = lo.tolist(), hi.tolist()
    boxes = enumerate(zip(lows.tolist(), highs.tolist(), strict=True))
    return np.array([i for i, ((bx0, by0, bz0), (bx1, by1, bz1)) in boxes
                     if x0 <= bx1 and x1 >= bx0 and y0 <= by1 and y1 >= by0 and z0 <= bz1 and z1 >= bz0], dtype=np.intp)


def point_in_any_box(point_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> bool:
    """One (3,) point in at least one closed box: the batch test without the batching overhead."""
    return bool(np.any(np.all((lows <= point_m) & (point_m <= highs), axis=1)))


def _segments_hit_chunk(a_m: np.ndarray, b_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    seg_idx, box_idx = np.nonzero(_overlaps(np.minimum(a_m, b_m), np.maximum(a_m, b_m), lows, highs))
    hit = np.zeros(len(a_m), dtype=bool)
    if seg_idx.size == 0:
        return hit
    origin = a_m[seg_idx]
    meets = _slab_hits(origin, b_m[seg_idx] - origin, lows[box_idx], highs[box_idx])
    hit[seg_idx[meets]] = True
    return hit


def _slab_hits(origin: np.ndarray, direction: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """bool: segment origin + t * direction, t in [0, 1], meets the closed box, for the pairs the
    arguments broadcast to, the three axes last ((P, 3) each: (P,); a fan's (S, 1, 3) against (B, 3): (S, B)).

    Only for pairs whose bounding boxes overlap: that overlap is exact for the three face
    axes and guarantees that on an axis the segment does not move along, it already lies
    inside the slab, so only the moving axes need the division.
    """
    moving = direction != 0.0
    safe_direction = np.where(moving, direction, 1.0)
    with np.errstate(over="ignore"):  # a subnormal direction component gives +-inf, the right limit
        t_low = (lows - origin) / safe_direction
        t_high = (highs - origin) / safe_direction
    t_enter = np.where(moving, np.minimum(t_low, t_high), 0.0).max(axis=-1)
    t_exit = np.where(moving, np.maximum(t_low, t_high), 1.0).min(axis=-1)
    return t_enter <= t_exit


def segment_meets_box(a: Vec3, b: Vec3, box: BoxBounds) -> bool:
    """`_slab_hits` for one segment a->b and one box on plain floats, for a caller asking about one segment at a
    time (numpy pays microseconds per call): the same rule, so the same answers. Only for a box the segment's
    bounding box meets."""
    x0, y0, z0, x1, y1, z1 = box
    enter, leave = 0.0, 1.0
    for origin, end, low, high in ((a[0], b[0], x0, x1), (a[1], b[1], y0, y1), (a[2], b[2], z0, z1)):
        direction = end - origin
        if direction == 0.0:
            continue  # the bounding boxes overlap, so the segment lies in this axis's slab
        t_low, t_high = (low - origin) / direction, (high - origin) / direction
        if t_low > t_high:
            t_low, t_high = t_high, t_low
        if t_low > enter:
            enter = t_low
        if t_high < leave:
            leave = t_high
    return enter <= leave


def nearest_box_distance(points_m: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index (N,) int, distance_m (N,)) of the nearest closed box to each point; 0 inside.

    With no boxes the indices are -1 and the distances inf.
    """
    count = len(points_m)
    index = np.full(count, -1, dtype=np.intp)
    distance = np.full(count, np.inf)
    if len(lows) == 0:
        return index, distance
    step = _rows_per_chunk(len(lows))
    for start in range(0, count, step):
        chunk = points_m[start : start + step, None, :]
        gap = np.maximum(np.maximum(lows - chunk, chunk - highs), 0.0)
        squared = np.einsum("nbk,nbk->nb", gap, gap)
        nearest = squared.argmin(axis=1)
        index[start : start + step] = nearest
        distance[start : start + step] = np.sqrt(squared[np.arange(len(nearest)), nearest])
    return index, distance
