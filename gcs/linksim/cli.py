"""`treehop-link`: a seeded lossy UDP relay between a ground station and a vehicle.

    treehop-link --listen 14550 --to 127.0.0.1:18570 --drop 20 --jitter 25 --seed 3

Ground peers send to --listen; the relay forwards to --to and sends what comes back to every
ground peer it has heard. Drop, latency, jitter, duplication, reordering and the bandwidth cap
are in the vehicle's simulated time (--speedup, the autopilot's). A live line of counts goes to
stderr (rewritten in place, 4 times a second) unless --quiet; a summary line at exit either way.
SIGINT or SIGTERM stops it with status 0; a bad option or a taken port is one line and status 2.
"""

import argparse
import signal
import sys
import threading
from dataclasses import replace

from gcs.linksim.core import Impairment
from gcs.linksim.relay import LinkOptions, LinkStatus, Outage, Relay, describe
from sim.errors import UserError

PROG = "treehop-link"
LATE_SHOWN_MS = 20.0  # behind by less is the select timer's grain (2 ms of wall time at speed-up 10)


def _address(text: str, default_host: str | None) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep:
        host = default_host or ""
    lowest = 0 if default_host else 1  # listening on port 0 takes any free port
    if not host or not port.isdigit() or not lowest <= int(port) < 65536:
        form = "PORT or HOST:PORT" if default_host else "HOST:PORT"
        raise argparse.ArgumentTypeError(f"{text!r}: expected {form}, e.g. 127.0.0.1:18570")
    return host, int(port)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # type: ignore[override]
        """One line and status 2, as every treehop command answers a user's mistake."""
        self.exit(2, f"{PROG}: error: {message} (see {PROG} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--listen", required=True, type=lambda t: _address(t, "0.0.0.0"), metavar="[HOST:]PORT",
                   help="where ground peers send (bind address, default host 0.0.0.0)")
    p.add_argument("--to", required=True, type=lambda t: _address(t, None), metavar="HOST:PORT",
                   help="the vehicle's MAVLink port, e.g. 127.0.0.1:18570 (the autopilot's GCS link, instance 0)")
    p.add_argument("--drop", type=float, default=0.0, metavar="PCT", help="loss each way, percent (default 0)")
    p.add_argument("--drop-up", type=float, metavar="PCT", help="loss ground -> vehicle, percent (default --drop)")
    p.add_argument("--drop-down", type=float, metavar="PCT", help="loss vehicle -> ground, percent (default --drop)")
    p.add_argument("--delay", type=float, default=50.0, metavar="MS", help="fixed latency each way, ms (default 50)")
    p.add_argument("--jitter", type=float, default=0.0, metavar="MS",
                   help="uniform +- random latency, ms (default 0); wider than the gap between datagrams, it reorders")
    p.add_argument("--duplicate", type=float, default=0.0, metavar="PCT", help="datagrams delivered twice, percent")
    p.add_argument("--reorder", type=float, default=0.0, metavar="PCT", help="held back --reorder-ms, percent")
    p.add_argument("--reorder-ms", type=float, default=30.0, metavar="MS", help="how long a reordered datagram is held")
    p.add_argument("--bandwidth", type=float, metavar="BYTES_PER_S",
                   help="cap each way, bytes per second; a backlog over 1 s is dropped (default: none)")
    p.add_argument("--seed", type=int, default=0, help="random seed: the same seed gives the same fates (default 0)")
    p.add_argument("--speedup", type=float, default=1.0,
                   help="the vehicle's --speedup: times and bandwidth are in its simulated time (default 1)")
    p.add_argument("--outage", type=Outage.parse, metavar="AT,FOR",
                   help="pass nothing either way for FOR s, AT s after the start (simulated seconds)")
    p.add_argument("--quiet", action="store_true", help="no live status line")
    return p


def options_from_args(args: argparse.Namespace) -> LinkOptions:
    both = Impairment(drop_pct=args.drop, delay_ms=args.delay, jitter_ms=args.jitter, duplicate_pct=args.duplicate,
                      reorder_pct=args.reorder, reorder_ms=args.reorder_ms, bandwidth_bytes_per_s=args.bandwidth)
    up = replace(both, drop_pct=args.drop if args.drop_up is None else args.drop_up)
    down = replace(both, drop_pct=args.drop if args.drop_down is None else args.drop_down)
    return LinkOptions(args.listen, args.to, up, down, args.seed, args.speedup)


def status_line(status: LinkStatus) -> str:
    """The live line: per direction received > delivered, and what was lost, duplicated or held back."""
    def side(name: str, c) -> str:
        line = f"{name} {c.received}>{c.delivered} drop {c.dropped}"
        if c.overflowed:
            line += f" full {c.overflowed}"
        if c.duplicated:
            line += f" dup {c.duplicated}"
        if c.reordered:
            line += f" reord {c.reordered}"
        if c.cut:
            line += f" cut {c.cut}"
        return line

    late = f" | late {status.late_ms:.0f} ms" if status.late_ms >= LATE_SHOWN_MS else ""
    return f"{side('up', status.up)} | {side('down', status.down)} | in flight {status.in_flight}{late}"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        options = options_from_args(args)
        relay = Relay(options)
    except UserError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    if args.outage is not None:
        relay.outage(args.outage.for_s, after_sim_s=args.outage.at_s)
    print(f"{PROG}: {describe(options, relay.port)}", file=sys.stderr, flush=True)

    def show(status: LinkStatus) -> None:
        sys.stderr.write(f"\r{status_line(status)}\x1b[K")
        sys.stderr.flush()

    try:
        relay.serve(stop, None if args.quiet else show)
    finally:
        relay.close()
    if not args.quiet:
        sys.stderr.write("\n")
    print(f"{PROG}: stopped; {status_line(relay.status())}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
