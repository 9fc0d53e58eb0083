"""Screenshot a run folder's recording as the Rerun viewer opens it: the default layout, no display needed.

    python tools/screenshot_recording.py RUN_DIR OUT.png [--window-size 1600x900] [--colours 256]

Opens every .rrd in RUN_DIR in the real viewer (`rerun --screenshot-to`) inside a private Xvfb
server and writes what the viewer shows after loading them. The viewer renders with wgpu on Mesa's
software Vulkan driver (lavapipe): the GL backend lacks the R32Float format the viewer needs, so Vulkan
is forced. Xvfb runs with `-extension Composite`, which turns Composite off, the set-up the viewer is
known to render in. The screen is twice the window's size, so X's pointer, which starts at the screen's
centre, is off the window and hovers over nothing. Needs the Debian/Ubuntu packages xvfb and
mesa-vulkan-drivers.

The viewer draws at two pixels per point; the PNG is scaled back to the window size and reduced to a
palette (--colours) so it is small enough to keep in the repository.
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import rerun_cli
from PIL import Image

XVFB_START_TIMEOUT_S = 10.0
VIEWER_TIMEOUT_S = 300.0
EXIT_USER_ERROR = 2


class ScreenshotError(Exception):
    """Why no screenshot could be taken, in one line."""


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    parser.add_argument("run_dir", type=pathlib.Path, help="run folder holding the flight's .rrd files")
    parser.add_argument("out", type=pathlib.Path, help="PNG to write")
    parser.add_argument("--window-size", default="1600x900", help="viewer window in points, WIDTHxHEIGHT")
    parser.add_argument("--colours", type=int, default=256, help="palette size of the PNG (0: full colour)")
    return parser.parse_args(argv)


def start_xvfb(width: int, height: int) -> tuple[subprocess.Popen, str]:
    """A private X server on a free display number (Xvfb picks it and writes it to -displayfd)."""
    binary = shutil.which("Xvfb")
    if binary is None:
        raise ScreenshotError("Xvfb not found: install the xvfb and mesa-vulkan-drivers packages")
    read_fd, write_fd = os.pipe()
    screen = f"{2 * width}x{2 * height}x24"
    server = subprocess.Popen([binary, "-displayfd", str(write_fd), "-screen", "0", screen, "-nolisten", "tcp",
                               "-extension", "Composite"], pass_fds=(write_fd,), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    os.close(write_fd)
    with os.fdopen(read_fd) as pipe:
        display = pipe.readline().strip()
    if not display:
        server.kill()
        server.wait()
        raise ScreenshotError("Xvfb did not start")
    return server, f":{display}"


def take_screenshot(rrd_paths: list[pathlib.Path], raw_png: pathlib.Path, window_size: str, display: str,
                    runtime_dir: str) -> None:
    binary = os.path.join(os.path.dirname(rerun_cli.__file__), "rerun")  # the viewer itself, not the Python shim
    env = {**os.environ, "DISPLAY": display, "WGPU_BACKEND": "vulkan", "XDG_RUNTIME_DIR": runtime_dir,
           "CI": "true"}  # CI=true: no first-run analytics banner or files
    env.pop("WAYLAND_DISPLAY", None)
    argv = [binary, "--renderer", "vulkan", "--port", "auto", "--window-size", window_size,
            "--screenshot-to", str(raw_png), *map(str, rrd_paths)]
    try:
        result = subprocess.run(argv, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                                timeout=VIEWER_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise ScreenshotError(f"the viewer took more than {VIEWER_TIMEOUT_S:.0f} s") from None
    if result.returncode != 0 or not raw_png.is_file():
        last = (result.stderr.strip().splitlines() or ["no output"])[-1]
        raise ScreenshotError(f"the viewer exited with status {result.returncode}: {last}")


def write_png(raw_png: pathlib.Path, out: pathlib.Path, width: int, height: int, colours: int) -> None:
    with Image.open(raw_png) as image:
        picture = image.convert("RGB").resize((width, height), Image.Resampling.LANCZOS)
    if colours:
        picture = picture.quantize(colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    picture.save(out, optimize=True)


def screenshot(run_dir: pathlib.Path, out: pathlib.Path, window_size: str, colours: int) -> None:
    rrd_paths = sorted(run_dir.glob("*.rrd"))
    if not rrd_paths:
        raise ScreenshotError(f"{run_dir}: no .rrd files; give a run folder written by treehop-gcs fly")
    width, height = (int(v) for v in window_size.split("x"))
    server, display = start_xvfb(width, height)
    try:
        with tempfile.TemporaryDirectory(prefix="treehop-screenshot-") as scratch:
            os.chmod(scratch, 0o700)  # XDG_RUNTIME_DIR must be private
            raw_png = pathlib.Path(scratch) / "raw.png"
            take_screenshot(rrd_paths, raw_png, window_size, display, scratch)
            write_png(raw_png, out, width, height, colours)
    finally:
        server.terminate()
        server.wait()


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    parts = args.window_size.split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) > 0 for p in parts):
        print(f"screenshot_recording: --window-size {args.window_size!r} is not WIDTHxHEIGHT, e.g. 1600x900",
              file=sys.stderr)
        return EXIT_USER_ERROR
    try:
        screenshot(args.run_dir, args.out, args.window_size, args.colours)
    except ScreenshotError as error:
        print(f"screenshot_recording: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    print(f"wrote {args.out} ({args.out.stat().st_size // 1024} KiB) from {args.run_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
