"""Every shipped map (and the course's maps) parses, has free endpoints, and is solvable.

Solvability is checked by connected components of free grid nodes. A grid edge is axis-parallel
and shorter than the thinnest inflated box (2 x the smallest inflation, 1.3 m by default), so
an edge whose two endpoints are free cannot cross a box; grid connectivity therefore proves
that a collision-free path exists (a missed narrow gap can only make the check fail).
"""

import numpy as np
import pytest
from scipy import ndimage

from sim.errors import UserError
from sim.world import World, check_endpoint, load_map, parse_map
from sim.world.forest import ForestSpec, forest_map_text
from tests.conftest import SHARED_MAPS_DIR, SHIPPED_MAPS_DIR, shared_maps, shipped_maps

pytestmark = pytest.mark.unit

GRID_SPACING_M = 0.25
ENDPOINT_CLEARANCE_M = 1.0


def grid_connected(world: World, start, goal, spacing_m: float = GRID_SPACING_M) -> bool:
    assert spacing_m < 2 * world.inflation_m.min(), "edges must be shorter than the thinnest inflated box"
    axes = [
        np.arange(np.ceil(lo / spacing_m) * spacing_m, hi, spacing_m)
        for lo, hi in zip(world.free_min_m, world.free_max_m, strict=True)
    ]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    free = world.points_free(nodes.reshape(-1, 3)).reshape(nodes.shape[:3])
    labels, _ = ndimage.label(free)  # face (6-) connectivity: axis-parallel edges only
    free_nodes = nodes[free]
    free_labels = labels[free]

    def components(point) -> set[int]:
        point = np.asarray(point, dtype=float)
        nearest = np.argsort(np.linalg.norm(free_nodes - point, axis=1))[:64]
        joined = world.segments_free(np.repeat(point[None, :], len(nearest), axis=0), free_nodes[nearest])
        return set(free_labels[nearest[joined]].tolist())

    return bool(components(start) & components(goal))


@pytest.mark.parametrize("path", shipped_maps(), ids=lambda p: p.name)
def test_shipped_map_endpoints_are_free_clear_and_grounded(path):
    world_map = load_map(path)
    world = World(world_map)
    for role in ("start", "goal"):
        point = world_map.endpoint_enu_m(role)
        check_endpoint(world, point, role)
        assert world.clearance_m(point[None, :])[0] >= ENDPOINT_CLEARANCE_M
        assert world.boundary_distance_m(point[None, :])[0] >= ENDPOINT_CLEARANCE_M
        assert world_map.support_height_m(*point, 0.15, 0.15) == world_map.boundary.min_m[2], "not above a block"
    assert world_map.boundary.size_m[2] >= 6.0


@pytest.mark.parametrize("path", shipped_maps(), ids=lambda p: p.name)
def test_shipped_map_is_solvable_but_not_in_a_straight_line(path):
    world_map = load_map(path)
    world = World(world_map)
    assert not world.segment_free(world_map.start_enu_m, world_map.goal_enu_m)
    assert grid_connected(world, world_map.start_enu_m, world_map.goal_enu_m)


def test_the_demo_forest_is_short():
    world_map = load_map(SHIPPED_MAPS_DIR / "forest.txt")
    assert 20.0 <= np.linalg.norm(world_map.goal_enu_m - world_map.start_enu_m) <= 30.0


def test_the_slot_closes_with_a_slightly_larger_margin():
    world_map = load_map(SHIPPED_MAPS_DIR / "slot.txt")
    # The wall's two pieces span the whole map; the slot is the x gap between their inflated boxes.
    default = World(world_map)
    gap_m = default.inflated_min_m[1, 0] - default.inflated_max_m[0, 0]
    assert gap_m == pytest.approx(0.1)
    closed = World(world_map, margin_m=0.55)
    assert closed.inflated_min_m[1, 0] <= closed.inflated_max_m[0, 0]
    assert not grid_connected(closed, world_map.start_enu_m, world_map.goal_enu_m)


@pytest.mark.parametrize("seed", [11, 12])
def test_generated_forests_are_solvable_and_seeded(seed):
    spec = ForestSpec(size_m=(30.0, 16.0, 7.0), trees=30)
    text = forest_map_text(spec, np.random.default_rng(seed))
    assert text == forest_map_text(spec, np.random.default_rng(seed))
    world_map = parse_map(text)
    assert len(world_map.blocks) == 2 * spec.trees
    world = World(world_map)
    check_endpoint(world, world_map.start_enu_m, "start")
    check_endpoint(world, world_map.goal_enu_m, "goal")
    assert grid_connected(world, world_map.start_enu_m, world_map.goal_enu_m)


# The course's documented endpoints (reference: course-p2a.md section 9).
COURSE_ENDPOINTS = {
    "map4.txt": (
        (7.954360487979886, 6.822833826909669, 1.058209137433761),
        (44.304797815557095, 29.328280798754054, 4.454834705539382),
    ),
    "map1.txt": ((5.0, 17.5, 2.0), (5.0, -3.0, 3.5)),
}


@pytest.mark.parametrize("path", shared_maps(), ids=lambda p: p.name)
def test_course_maps_answer_queries(path, rng):
    world = World(load_map(path))
    samples = world.sample_free(rng, 200)
    assert world.points_free(samples).all()
    assert np.all(world.clearance_m(samples) > 0.0)
    if path.name in COURSE_ENDPOINTS:
        start, goal = COURSE_ENDPOINTS[path.name]
        assert grid_connected(world, start, goal)


def test_map4_endpoint_figures_match_the_reference():
    world = World(load_map(SHARED_MAPS_DIR / "map4.txt"))
    start, goal = (np.array(p) for p in COURSE_ENDPOINTS["map4.txt"])
    np.testing.assert_allclose(world.clearance_m(np.array([start, goal])), [6.26, 25.1], atol=0.01)
    assert np.linalg.norm(goal - start) == pytest.approx(42.89, abs=0.01)
    # The start is 1.058 m up and the goal 0.695 m from x = 45: free with the default inflation
    # (0.75 m vertical, 0.65 m horizontal), but a 0.6 m margin puts the goal too near the wall.
    check_endpoint(world, start, "start")
    check_endpoint(world, goal, "goal")
    with pytest.raises(UserError, match=r"goal .* is 0.695 m from the boundary wall xmax = 45.*more than 0.75 m"):
        check_endpoint(World(world.world_map, margin_m=0.6), goal, "goal")
