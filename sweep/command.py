"""`treehop-gcs sweep CONFIG.toml`: every flight of the config, in-process, locally or on a Dask cluster;
the results table, the plots (PNG) and sweep.rrd in the output folder."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

from sim.errors import UserError


def local_workers() -> int:
    """One worker per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "sweep", help="fly every combination of a config's maps, seeds, wind, speeds, modes and planner settings",
        description="Plan and fly every combination the config lists, each flight in-process on the autopilot's "
                    "own vehicle (lockstep, no sockets), and write results.csv, the plots (PNG) and sweep.rrd.")
    parser.add_argument("config", type=pathlib.Path, help="sweep config (TOML; see sweeps/example.toml)")
    parser.add_argument("--out", type=pathlib.Path, metavar="DIR",
                        help="output folder (default runs/sweep-<config>-<time>)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help=f"local worker processes (default one per core: {local_workers()})")
    parser.add_argument("--cluster", metavar="ADDRESS",
                        help="run the flights on the Dask scheduler at ADDRESS (tcp://host:8786) instead")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    # Here, not at the top: every treehop-gcs command registers this one, and only a sweep needs the vehicle.
    from sweep.config import load_sweep
    from sweep.flight import internal_errors
    from sweep.progress import Progress, clock_text
    from sweep.report import write_report
    from sweep.runner import run_cluster, run_local
    from sweep.table import Row

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers {args.workers}: must be at least 1")
    if args.workers is not None and args.cluster is not None:
        raise UserError("--workers sizes the local pool; a --cluster has its own workers: give one of them")
    config = load_sweep(args.config)
    out_dir = args.out or pathlib.Path("runs") / f"sweep-{args.config.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:  # before any flight: a folder that cannot be written would lose the whole sweep
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out_dir}: {exc.strerror}: choose a folder you can write") from None
    where = f"on the Dask cluster at {args.cluster}" if args.cluster else \
        f"on {args.workers or local_workers()} local worker processes"
    print(f"sweep {args.config}: {config.describe()} {where}", flush=True)
    progress = Progress(len(config.jobs))

    def done(row: Row) -> None:
        progress.flight_done(bool(row["reached_goal"]))

    if args.cluster:
        rows = run_cluster(args.cluster, config.jobs, done)
    else:
        rows = run_local(config.jobs, args.workers or local_workers(), done)
    elapsed_s = progress.elapsed_s
    print(f"{len(rows)} flights in {clock_text(elapsed_s)} ({60.0 * len(rows) / max(elapsed_s, 1e-9):.1f} "
          f"flights/min), {progress.reached} reached the goal", flush=True)
    for line in write_report(rows, out_dir):
        print(line)
    sys.stdout.flush()
    defects = internal_errors(rows)
    if defects:
        flights = ", ".join(map(str, defects))
        print(f"treehop-gcs sweep: {len(defects)} flight(s) hit an internal error (flight {flights}): the failure "
              f"column of results.csv says what and where; please report it", file=sys.stderr)
        return 1
    return 0
