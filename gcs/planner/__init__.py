"""Path planning in the inflated world: validity checking, RRT*, informed sampling, path simplification.

The split follows OMPL: `validity` answers "is this state / motion free", `rrt_star` grows the tree,
`sampling` draws the states it grows toward, `simplify` post-processes the path it returns.
"""
