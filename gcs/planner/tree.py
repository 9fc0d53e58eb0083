"""The RRT* tree over node arrays that double when full: vectorised nearest/near queries, rewiring with cost
propagation."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class TreeEvent:
    """Node `child`'s parent became `parent` at planner iteration `iteration` (a new node or a rewire)."""

    iteration: int
    child: int
    parent: int


class Tree:
    """Nodes in ENU metres with parent indices and cost-to-come (path length, metres) from the root."""

    def __init__(self, root_enu_m: np.ndarray, capacity: int) -> None:
        self.pos_enu_m = np.empty((max(1, capacity) + 1, 3))
        self.parent = np.full(len(self.pos_enu_m), -1, dtype=np.int64)
        self.cost_m = np.zeros(len(self.pos_enu_m))
        self.pos_enu_m[0] = root_enu_m
        self.size = 1
        self._children: list[list[int]] = [[]]
        self.events: list[TreeEvent] = []

    def squared_distances(self, point_enu_m: np.ndarray) -> np.ndarray:
        """Squared distance (m^2) from every node to `point_enu_m`."""
        delta = self.pos_enu_m[: self.size] - point_enu_m
        return np.einsum("ij,ij->i", delta, delta)

    def add(self, point_enu_m: np.ndarray, parent: int, cost_m: float, iteration: int) -> int:
        index = self.size
        if index == len(self.pos_enu_m):
            self._grow()
        self.pos_enu_m[index] = point_enu_m
        self.parent[index] = parent
        self.cost_m[index] = cost_m
        self._children.append([])
        self._children[parent].append(index)
        self.size += 1
        self.events.append(TreeEvent(iteration, index, parent))
        return index

    def _grow(self) -> None:
        # Greedy connection adds several nodes an iteration, so the iteration count does not bound the size.
        extra = len(self.pos_enu_m)
        self.pos_enu_m = np.vstack([self.pos_enu_m, np.empty((extra, 3))])
        self.parent = np.concatenate([self.parent, np.full(extra, -1, dtype=np.int64)])
        self.cost_m = np.concatenate([self.cost_m, np.zeros(extra)])

    def rewire(self, node: int, new_parent: int, new_cost_m: float, iteration: int) -> None:
        """Hang `node` under `new_parent` at `new_cost_m` and lower its whole subtree's costs by the same amount."""
        self._children[int(self.parent[node])].remove(node)
        self._children[new_parent].append(node)
        self.parent[node] = new_parent
        decrease_m = self.cost_m[node] - new_cost_m
        stack = [node]
        while stack:
            current = stack.pop()
            self.cost_m[current] -= decrease_m
            stack.extend(self._children[current])
        self.events.append(TreeEvent(iteration, node, new_parent))

    def path_to(self, node: int) -> np.ndarray:
        """Node positions from the root to `node`, (k, 3)."""
        indices = []
        while node >= 0:
            indices.append(node)
            node = int(self.parent[node])
        return self.pos_enu_m[indices[::-1]].copy()
