"""The planner's broad phase: a uniform grid over the inflated boxes, and exact tests of one point or one
short segment against the few boxes it hands back, on plain floats.

RRT* asks about one point or one short segment at a time, and numpy pays microseconds per call whatever
the array's size: here a query costs a few float comparisons per nearby box. The rule is World's (free
points strictly inside the shrunk boundary, boxes closed, the exact slab test with the segment's first
point as origin), and so is every answer, to the bit.
"""

import math

from sim.vec3 import Vec3
from sim.world import World
from sim.world.geometry import BoxBounds, segment_meets_box

MAX_CELLS = 4096  # the grid's size bound: the cell grows with the map
MIN_CELL_M = 1.0  # below this a short segment would span many cells for few boxes
MAX_SEGMENT_CELLS = 64  # a segment whose bounding box spans more cells (and boxes) goes to World's numpy test

Point = Vec3


class BoxGrid:
    """The inflated boxes of `world`, listed in every grid cell their closed extent meets."""

    def __init__(self, world: World) -> None:
        self._world = world
        (x0, y0, z0), (x1, y1, z1) = world.free_min_m.tolist(), world.free_max_m.tolist()
        self._free_min: Point = (x0, y0, z0)
        self._free_max: Point = (x1, y1, z1)
        self._cell_m = max(MIN_CELL_M, ((x1 - x0) * (y1 - y0) * (z1 - z0) / MAX_CELLS) ** (1.0 / 3.0))
        nx, ny, nz = (max(1, math.ceil(extent_m / self._cell_m)) for extent_m in (x1 - x0, y1 - y0, z1 - z0))
        self._shape = (nx, ny, nz)
        self._boxes: list[BoxBounds] = [
            (lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
            for lo, hi in zip(world.inflated_min_m.tolist(), world.inflated_max_m.tolist(), strict=True)
        ]
        cells: list[list[int]] = [[] for _ in range(self._shape[0] * self._shape[1] * self._shape[2])]
        for index, box in enumerate(self._boxes):
            for cell in self._cells_between((box[0], box[1], box[2]), (box[3], box[4], box[5])):
                cells[cell].append(index)
        self._cells = [tuple(boxes) for boxes in cells]

    def _cell_ranges(self, lo: Point, hi: Point) -> tuple[range, range, range]:
        """The cells' index ranges per axis over the box lo-hi; monotonic in each coordinate (a division
        and a truncation, clamped), so a box's cells include the cell of every point it holds."""
        size = self._cell_m
        ranges = []
        for axis in range(3):
            origin, last = self._free_min[axis], self._shape[axis] - 1
            first = min(max(int((lo[axis] - origin) / size), 0), last)
            ranges.append(range(first, min(max(int((hi[axis] - origin) / size), 0), last) + 1))
        return ranges[0], ranges[1], ranges[2]

    def _inner_cell_ranges(self, lo: Point, hi: Point) -> tuple[range, range, range]:
        """`_cell_ranges` for a box inside the shrunk boundary, whose offsets are positive: no clamp below."""
        (x0, y0, z0), size, (nx, ny, nz) = self._free_min, self._cell_m, self._shape
        return (range(min(int((lo[0] - x0) / size), nx - 1), min(int((hi[0] - x0) / size), nx - 1) + 1),
                range(min(int((lo[1] - y0) / size), ny - 1), min(int((hi[1] - y0) / size), ny - 1) + 1),
                range(min(int((lo[2] - z0) / size), nz - 1), min(int((hi[2] - z0) / size), nz - 1) + 1))

    def _cells_between(self, lo: Point, hi: Point) -> list[int]:
        xs, ys, zs = self._cell_ranges(lo, hi)
        ny, nz = self._shape[1], self._shape[2]
        return [(x * ny + y) * nz + z for x in xs for y in ys for z in zs]

    def _inside_free_boundary(self, point: Point) -> bool:
        (x0, y0, z0), (x1, y1, z1) = self._free_min, self._free_max
        x, y, z = point
        return x0 < x < x1 and y0 < y < y1 and z0 < z < z1

    def point_free(self, point: Point) -> bool:
        """World.point_free for a point given as three floats."""
        if not self._inside_free_boundary(point):
            return False
        x, y, z = point
        (x0, y0, z0), size, (nx, ny, nz) = self._free_min, self._cell_m, self._shape
        # Inside the boundary every offset is positive: no clamp below.
        cell = (min(int((x - x0) / size), nx - 1) * ny + min(int((y - y0) / size), ny - 1)) * nz
        for index in self._cells[cell + min(int((z - z0) / size), nz - 1)]:
            bx0, by0, bz0, bx1, by1, bz1 = self._boxes[index]
            if bx0 <= x <= bx1 and by0 <= y <= by1 and bz0 <= z <= bz1:
                return False
        return True

    def segment_free(self, a: Point, b: Point) -> bool:
        """World.segment_free for endpoints given as three floats each."""
        if not (self._inside_free_boundary(a) and self._inside_free_boundary(b)):
            return False
        lo: Point = (min(a[0], b[0]), min(a[1], b[1]), min(a[2], b[2]))
        hi: Point = (max(a[0], b[0]), max(a[1], b[1]), max(a[2], b[2]))
        xs, ys, zs = self._inner_cell_ranges(lo, hi)
        cell_count = len(xs) * len(ys) * len(zs)
        nearby: range | set[int]
        if cell_count > len(self._boxes):
            nearby = range(len(self._boxes))  # a long segment in a map of few boxes: all of them are fewer
        elif cell_count > MAX_SEGMENT_CELLS:
            return self._world.segment_free(a, b)
        else:
            cells, ny, nz = self._cells, self._shape[1], self._shape[2]
            nearby = set()
            for x in xs:
                for y in ys:
                    row = (x * ny + y) * nz
                    for z in zs:
                        nearby.update(cells[row + z])
        for index in nearby:
            x0, y0, z0, x1, y1, z1 = box = self._boxes[index]
            if (lo[0] <= x1 and hi[0] >= x0 and lo[1] <= y1 and hi[1] >= y0 and lo[2] <= z1 and hi[2] >= z0
                    and segment_meets_box(a, b, box)):
                return False
        return True

