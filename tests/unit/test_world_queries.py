"""World's batch queries against plain per-box Python references and against dense sampling."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from sim.errors import UserError
from sim.world import Block, Box, World, WorldMap, geometry

pytestmark = pytest.mark.unit

# Half-metre grid values make touching and axis-parallel cases common; free floats make generic ones.
coordinate = st.one_of(st.integers(-8, 8).map(lambda i: i / 2), st.floats(-4.0, 4.0, allow_nan=False))
point = st.tuples(coordinate, coordinate, coordinate)
size = st.one_of(st.sampled_from([0.5, 1.0, 2.0]), st.floats(0.05, 3.0))
box_corners = st.tuples(point, st.tuples(size, size, size)).map(
    lambda ps: (ps[0], tuple(lo + s for lo, s in zip(ps[0], ps[1], strict=True)))
)


def make_map(corners, boundary=((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))):
    blocks = tuple(Block(box=Box(lo, hi), rgb=(0, 0, 0), line=i + 2) for i, (lo, hi) in enumerate(corners))
    return WorldMap(boundary=Box(*boundary), blocks=blocks)


def ref_segment_hits_box(a, b, lo, hi):
    """Liang-Barsky clipping of the closed segment against one closed box, one axis at a time."""
    t_in, t_out = 0.0, 1.0
    for k in range(3):
        d = b[k] - a[k]
        if d == 0.0:
            if a[k] < lo[k] or a[k] > hi[k]:
                return False
            continue
        t_lo, t_hi = (lo[k] - a[k]) / d, (hi[k] - a[k]) / d
        t_in, t_out = max(t_in, min(t_lo, t_hi)), min(t_out, max(t_lo, t_hi))
        if t_in > t_out:
            return False
    return True


def ref_point_in_box(p, lo, hi):
    return all(lo[k] <= p[k] <= hi[k] for k in range(3))


def ref_box_distance(p, lo, hi):
    return math.sqrt(sum(max(lo[k] - p[k], 0.0, p[k] - hi[k]) ** 2 for k in range(3)))


def inflated(world):
    return list(zip(world.inflated_min_m.tolist(), world.inflated_max_m.tolist(), strict=True))


@settings(max_examples=80, deadline=None)
@given(st.lists(box_corners, max_size=6), st.lists(st.tuples(point, point), min_size=1, max_size=12))
def test_segments_free_matches_per_box_reference(corners, segments):
    world = World(make_map(corners), margin_m=0.25, vehicle_half_extents_m=(0.1, 0.2, 0.3))
    a = np.array([s[0] for s in segments])
    b = np.array([s[1] for s in segments])
    expected = [
        world.inside_free_boundary(np.array([sa, sb])).all()
        and not any(ref_segment_hits_box(sa, sb, lo, hi) for lo, hi in inflated(world))
        for sa, sb in segments
    ]
    assert world.segments_free(a, b).tolist() == expected
    assert [world.segment_free(sa, sb) for sa, sb in segments] == expected


@settings(max_examples=80, deadline=None)
@given(st.lists(box_corners, max_size=6), point, st.lists(point, min_size=1, max_size=12))
def test_a_fan_of_segments_from_one_point_matches_per_box_reference(corners, origin, ends):
    world = World(make_map(corners), margin_m=0.25, vehicle_half_extents_m=(0.1, 0.2, 0.3))
    expected = [
        world.inside_free_boundary(np.array([origin, end])).all()
        and not any(ref_segment_hits_box(origin, end, lo, hi) for lo, hi in inflated(world))
        for end in ends
    ]
    with np.errstate(all="raise"):
        assert world.segments_free_from(np.array(origin), np.array(ends)).tolist() == expected


@settings(max_examples=60, deadline=None)
@given(st.lists(box_corners, max_size=6), st.lists(point, min_size=1, max_size=20))
def test_point_queries_match_per_box_reference(corners, points):
    world = World(make_map(corners))
    array = np.array(points)
    expected_free = [
        all(world.free_min_m[k] < p[k] < world.free_max_m[k] for k in range(3))
        and not any(ref_point_in_box(p, lo, hi) for lo, hi in inflated(world))
        for p in points
    ]
    assert world.points_free(array).tolist() == expected_free
    assert [world.point_free(p) for p in points] == expected_free
    raw = [(b.box.min_m.tolist(), b.box.max_m.tolist()) for b in world.blocks]
    expected_clearance = [min((ref_box_distance(p, lo, hi) for lo, hi in raw), default=math.inf) for p in points]
    np.testing.assert_allclose(world.clearance_m(array), expected_clearance, rtol=1e-12, atol=1e-12)
    for p, clearance in zip(points, expected_clearance, strict=True):
        nearest = world.nearest_block(p)
        if not raw:
            assert nearest is None
            continue
        block, distance = nearest
        assert distance == pytest.approx(clearance, abs=1e-12)
        assert ref_box_distance(p, block.box.min_m.tolist(), block.box.max_m.tolist()) == pytest.approx(
            clearance, abs=1e-12
        )


def sampled_hit(a, b, lo, hi, samples):
    # (1 - t) a + t b lands exactly on both ends; a + t (b - a) can round the end b onto a face it stops short of.
    t = np.linspace(0.0, 1.0, samples)[:, None]
    points = (1.0 - t) * a + t * b
    return bool(np.all((points >= lo) & (points <= hi), axis=1).any())


@settings(max_examples=80, deadline=None)
@given(box_corners, point, point)
# Ends 3e-162 m short of the x = 0 face: outside the closed box, although a + (b - a) rounds to 0.
@example(((0.0, 0.0, 0.0), (0.5, 0.5, 0.5)), (-0.5, 0.0, 0.0), (-2.99e-162, 0.0, 0.0))
def test_exact_segment_test_agrees_with_dense_sampling(corners, a, b):
    """Sampling can only miss a hit shorter than its spacing, so compare outside that band.

    A segment meeting the box shrunk by `band` passes through a `band`-cube inside the box,
    so it stays inside for at least `band` of its length and the samples must catch it.
    """
    a, b = np.array(a), np.array(b)
    lo, hi = np.array(corners[0]), np.array(corners[1])
    samples = 4001
    band = 2.0 * np.linalg.norm(b - a) / (samples - 1) + 1e-9
    exact = geometry.segments_hit_any_box(a[None], b[None], lo[None], hi[None])[0]
    sampled = sampled_hit(a, b, lo, hi, samples)
    if sampled:
        assert exact
    if np.all(hi - lo > 2 * band):
        if geometry.segments_hit_any_box(a[None], b[None], (lo + band)[None], (hi - band)[None])[0]:
            assert sampled


def test_touching_an_inflated_face_is_a_collision():
    world = World(make_map([((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))]), margin_m=0.5, vehicle_half_extents_m=(0.0, 0.0, 0.0))
    on_face = np.array([[1.5, 0.5, 0.5]])
    assert not world.points_free(on_face)[0]
    assert world.points_free(on_face + [1e-9, 0, 0])[0]
    assert not world.segment_free((3.0, 0.5, 0.5), (1.5, 0.5, 0.5))  # ends on the face
    assert not world.segment_free((3.0, 1.5, 0.5), (-3.0, 1.5, 0.5))  # slides along the y face's plane
    assert world.segment_free((3.0, 1.5 + 1e-9, 0.5), (-3.0, 1.5 + 1e-9, 0.5))


def test_shrunk_boundary_is_open():
    world = World(make_map([]), margin_m=0.5, vehicle_half_extents_m=(0.0, 0.0, 0.0))
    assert not world.points_free(np.array([[-9.5, 0.0, 0.0]]))[0]
    assert world.points_free(np.array([[-9.4999, 0.0, 0.0]]))[0]
    assert not world.segment_free((0.0, 0.0, 0.0), (0.0, 0.0, 9.5))


def test_degenerate_and_axis_parallel_segments_raise_no_warnings():
    world = World(make_map([((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))]))
    a = np.array([[3.0, 0.5, 0.5], [0.5, 0.5, 3.0], [4.0, 4.0, 4.0], [0.5, 0.5, 0.5], [-0.65, 5.0, 0.5]])
    b = np.array([[-3.0, 0.5, 0.5], [0.5, 0.5, 3.0], [4.0, 4.0, 4.0], [0.5, 0.5, 0.5], [-0.65, -5.0, 0.5]])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        assert world.segments_free(a, b).tolist() == [False, True, True, False, False]
        assert [world.segment_free(sa, sb) for sa, sb in zip(a, b, strict=True)] == [False, True, True, False, False]


def test_batches_larger_than_a_chunk_match_single_queries(rng):
    corners = [((x, y, 0.0), (x + 0.4, y + 0.4, 3.0)) for x in range(-8, 8, 2) for y in range(-8, 8, 2)]
    world = World(make_map(corners))
    count = geometry.PAIR_CHUNK // len(corners) * 3 + 7
    a = rng.uniform(-9, 9, (count, 3))
    b = a + rng.normal(0.0, 1.5, (count, 3))
    batch = world.segments_free(a, b)
    assert 0 < batch.sum() < count
    picks = rng.choice(count, 40, replace=False)
    assert [world.segment_free(a[i], b[i]) for i in picks] == batch[picks].tolist()
    fan = world.segments_free_from(a[0], b)
    assert 0 < fan.sum() < count
    assert [world.segment_free(a[0], b[i]) for i in picks] == fan[picks].tolist()
    points = rng.uniform(-9, 9, (count, 3))
    picked_clearance = [world.clearance_m(points[i : i + 1])[0] for i in picks]
    np.testing.assert_array_equal(world.clearance_m(points)[picks], picked_clearance)


def test_many_points_against_few_boxes_match_single_queries(rng):
    """The box-at-a-time batch kernel (many points per box), with points on faces and edges."""
    world = World(make_map([((-2.0, -2.0, -2.0), (1.0, 0.5, 3.0)), ((0.5, 0.0, -1.0), (4.0, 4.0, 1.0))]))
    on_faces = rng.integers(-12, 12, (300, 3)) / 2 + rng.choice([-1.0, 1.0], (300, 1)) * world.inflation_m
    points = np.vstack([on_faces, rng.uniform(-9, 9, (300, 3))])
    assert len(points) >= geometry.POINTS_PER_BOX_LOOP * len(world.blocks)
    free = world.points_free(points)
    assert 0 < free.sum() < len(points)
    assert free.tolist() == [world.point_free(p) for p in points]


def test_boundary_distance_is_signed():
    world = World(make_map([]))
    distances = world.boundary_distance_m(np.array([[0.0, 0.0, 0.0], [9.0, 0.0, -9.5], [10.0, 0, 0], [11.0, 0, 0]]))
    np.testing.assert_allclose(distances, [10.0, 0.5, 0.0, -1.0])


def test_sample_free_is_free_seeded_and_uniform():
    world = World(
        make_map([((-10.0, -10.0, -10.0), (0.0, 10.0, 10.0))]), margin_m=0.0, vehicle_half_extents_m=(0, 0, 0)
    )
    samples = world.sample_free(np.random.default_rng(7), 4000)
    assert samples.shape == (4000, 3)
    assert world.points_free(samples).all()
    np.testing.assert_array_equal(samples, world.sample_free(np.random.default_rng(7), 4000))
    # The free half is x in (0, 10): uniform there means a mean near 5 and a spread near 10 / sqrt(12).
    assert samples[:, 0].mean() == pytest.approx(5.0, abs=0.2)
    assert samples[:, 0].std() == pytest.approx(10.0 / math.sqrt(12.0), abs=0.1)
    assert world.sample_free(np.random.default_rng(7), 0).shape == (0, 3)


def test_sample_free_without_free_space_is_a_user_error():
    world = World(make_map([((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))]))
    with pytest.raises(UserError, match="too small to sample"):
        world.sample_free(np.random.default_rng(1), 10)


@pytest.mark.parametrize(
    "margin, half, problem",
    [
        (-0.1, (0.1, 0.1, 0.1), "margin"),
        (math.nan, (0.1, 0.1, 0.1), "margin"),
        (0.5, (0.1, -1, 0.1), "half-extents"),
        (9.9, (0.1, 0.1, 0.1), "no free space"),
    ],
)
def test_bad_margin_or_vehicle_is_a_user_error(margin, half, problem):
    with pytest.raises(UserError, match=problem):
        World(make_map([]), margin_m=margin, vehicle_half_extents_m=half)


def test_query_shapes_are_checked():
    world = World(make_map([]))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        world.points_free(np.zeros(3))
    with pytest.raises(ValueError, match="differ in shape"):
        world.segments_free(np.zeros((2, 3)), np.zeros((3, 3)))


def test_a_subnormal_direction_is_exact_and_quiet():
    world = World(make_map([((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))]), margin_m=0.0, vehicle_half_extents_m=(0.0, 0.0, 0.0))
    tiny = 5e-310
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not world.segment_free((2.0, 0.0, 0.5), (-2.0, tiny, 0.5))  # on the y = 0 face
        assert world.segments_free(np.array([[2.0, -tiny, 0.5]]), np.array([[-2.0, -2 * tiny, 0.5]])).tolist() == [True]
