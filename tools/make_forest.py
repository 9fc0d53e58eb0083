"""Write a seeded random forest map (course format, with `# start` / `# goal` lines).

    python tools/make_forest.py --trees 120 --size 50,40,8 --seed 3 --output forest120.txt

The same options and seed always write the same file. Sizes are metres; trunk and canopy
sizes vary by +-20% per tree. Exit status 2 with one line on stderr for bad options or a
forest that does not fit.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

from sim.errors import UserError
from sim.world import parse_point
from sim.world.forest import ForestSpec, default_endpoints, forest_map_text


def build_parser() -> argparse.ArgumentParser:
    defaults = ForestSpec()
    parser = argparse.ArgumentParser(prog="make_forest.py", description=__doc__.splitlines()[0])
    parser.add_argument("--size", default=",".join(f"{v:g}" for v in defaults.size_m), metavar="X,Y,Z",
                        help="boundary size, m (default %(default)s)")
    parser.add_argument("--trees", type=int, default=defaults.trees, help="number of trees (default %(default)s)")
    parser.add_argument("--trunk-width", type=float, default=defaults.trunk_width_m, help="trunk width, m")
    parser.add_argument("--canopy-base", type=float, default=defaults.canopy_base_m, help="canopy underside height, m")
    parser.add_argument("--canopy-width", type=float, default=defaults.canopy_width_m, help="canopy width, m")
    parser.add_argument("--canopy-depth", type=float, default=defaults.canopy_depth_m, help="canopy thickness, m")
    parser.add_argument("--min-gap", type=float, default=defaults.min_gap_m,
                        help="least free gap between trunks and to the walls, m (default %(default)s)")
    parser.add_argument("--start", metavar="X,Y,Z", help="start point written into the map (default: west end)")
    parser.add_argument("--goal", metavar="X,Y,Z", help="goal point written into the map (default: east end)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default %(default)s)")
    parser.add_argument("--output", "-o", default="-", help="output file, '-' for stdout (default)")
    return parser


def spec_from_args(args: argparse.Namespace) -> ForestSpec:
    def point(text: str | None, role: str) -> tuple[float, float, float] | None:
        return tuple(float(v) for v in parse_point(text, role)) if text else None  # type: ignore[return-value]

    return ForestSpec(
        size_m=point(args.size, "size"),  # type: ignore[arg-type]
        trees=args.trees,
        trunk_width_m=args.trunk_width,
        canopy_base_m=args.canopy_base,
        canopy_width_m=args.canopy_width,
        canopy_depth_m=args.canopy_depth,
        min_gap_m=args.min_gap,
        start_enu_m=point(args.start, "start"),
        goal_enu_m=point(args.goal, "goal"),
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        spec = spec_from_args(args)
        text = forest_map_text(spec, np.random.default_rng(args.seed), header(spec, args.seed))
    except UserError as error:
        print(f"make_forest.py: error: {error}", file=sys.stderr)
        return 2
    if args.output == "-":
        sys.stdout.write(text)
    else:
        pathlib.Path(args.output).write_text(text)
    return 0


def header(spec: ForestSpec, seed: int) -> str:
    """The map's opening comment: what it is and the command that writes it again."""
    start, goal = default_endpoints(spec)

    def xyz(values) -> str:
        return ",".join(f"{v:g}" for v in values)

    command = (
        f"python tools/make_forest.py --size {xyz(spec.size_m)} --trees {spec.trees} "
        f"--trunk-width {spec.trunk_width_m:g} --canopy-base {spec.canopy_base_m:g} "
        f"--canopy-width {spec.canopy_width_m:g} --canopy-depth {spec.canopy_depth_m:g} "
        f"--min-gap {spec.min_gap_m:g} --start {xyz(start)} --goal {xyz(goal)} --seed {seed}"
    )
    return f"Random forest: {spec.trees} trees (trunks and canopies), seed {seed}.\nWritten by: {command}"


if __name__ == "__main__":
    sys.exit(main())
