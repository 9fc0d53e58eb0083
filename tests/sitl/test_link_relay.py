"""treehop-link over loopback: the real socket loop in process, and the command line as a subprocess."""

import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from gcs.linksim import Impairment, LinkOptions, Relay
from gcs.linksim.cli import status_line

pytestmark = pytest.mark.sitl

LOCAL = "127.0.0.1"


def udp_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((LOCAL, 0))
    sock.settimeout(0.5)
    return sock


def drain(sock: socket.socket, quiet_s: float = 0.3) -> list[bytes]:
    sock.settimeout(quiet_s)
    out = []
    try:
        while True:
            out.append(sock.recv(65535))
    except TimeoutError:
        return out


@pytest.fixture
def ends():
    vehicle, ground, other = udp_socket(), udp_socket(), udp_socket()
    yield vehicle, ground, other
    for sock in (vehicle, ground, other):
        sock.close()


def start_relay(vehicle: socket.socket, up: Impairment, down: Impairment, seed: int = 1):
    relay = Relay(LinkOptions((LOCAL, 0), vehicle.getsockname(), up, down, seed))
    stop = threading.Event()
    thread = threading.Thread(target=relay.serve, args=(stop,), daemon=True)
    thread.start()
    return relay, stop, thread


def test_the_relay_forwards_both_ways_drops_what_it_is_told_and_counts_it(ends):
    vehicle, ground, other = ends
    relay, stop, thread = start_relay(vehicle, Impairment(drop_pct=30, delay_ms=5), Impairment(delay_ms=5))
    try:
        vehicle.sendto(b"before anyone spoke", (LOCAL, relay.port))
        for i in range(400):
            ground.sendto(b"up %d" % i, (LOCAL, relay.port))
            time.sleep(0.0005)
        arrived = drain(vehicle)
        vehicle_address = vehicle.getsockname()
        second: list[bytes] = []
        second_sends = 0
        while not second and second_sends < 20:  # the way up loses 30%
            second_sends += 1
            other.sendto(b"a second ground peer", (LOCAL, relay.port))
            second = drain(vehicle, 0.1)
        assert set(second) == {b"a second ground peer"}
        vehicle.sendto(b"down", (LOCAL, relay.port))
        assert drain(ground) == [b"down"] and drain(other) == [b"down"]
        assert vehicle_address == relay.options.to
    finally:
        stop.set()
        thread.join(timeout=2)
        relay.close()
    status = relay.status()
    assert 0.22 < 1 - len(arrived) / 400 < 0.38
    assert set(arrived) <= {b"up %d" % i for i in range(400)}
    assert status.up.received == 400 + second_sends
    assert status.up.dropped + status.up.delivered == status.up.received
    assert status.down.delivered == 1 and status.unroutable == 1 and status.ground_peers == 2


def test_delays_hold_in_the_vehicles_simulated_time(ends):
    vehicle, ground, _ = ends
    relay = Relay(LinkOptions((LOCAL, 0), vehicle.getsockname(), Impairment(delay_ms=400), Impairment(), speedup=4.0))
    stop = threading.Event()
    thread = threading.Thread(target=relay.serve, args=(stop,), daemon=True)
    thread.start()
    try:
        sent = time.monotonic()
        ground.sendto(b"x", (LOCAL, relay.port))
        vehicle.settimeout(2.0)
        assert vehicle.recv(100) == b"x"
        waited_s = time.monotonic() - sent
    finally:
        stop.set()
        thread.join(timeout=2)
        relay.close()
    assert 0.095 <= waited_s < 0.3   # 400 ms of simulated time at x4


def test_a_relay_that_fell_behind_says_by_how_much_in_simulated_time(ends):
    vehicle, ground, _ = ends
    clock_us = [0]
    relay = Relay(LinkOptions((LOCAL, 0), vehicle.getsockname(), Impairment(delay_ms=50), Impairment(), speedup=10.0),
                  clock_us=lambda: clock_us[0])
    stop = threading.Event()
    thread = threading.Thread(target=relay.serve, args=(stop,), daemon=True)
    thread.start()
    try:
        ground.sendto(b"x", (LOCAL, relay.port))
        deadline = time.monotonic() + 2.0
        while relay.status().in_flight == 0 and time.monotonic() < deadline:
            time.sleep(0.005)
        clock_us[0] = 205_000  # due at 5 ms of wall time (50 ms at x10), sent at 205 ms: the relay was paused
        vehicle.settimeout(2.0)
        assert vehicle.recv(100) == b"x"
    finally:
        stop.set()
        thread.join(timeout=2)
        relay.close()
    assert relay.status().late_ms == pytest.approx(2000.0)
    assert "late 2000 ms" in status_line(relay.status())


def run_cli(*args: str, timeout_s: float = 10.0) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "gcs.linksim", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout_s)


@pytest.mark.parametrize("args, expected", [
    (["--listen", "0", "--to", "127.0.0.1:9", "--drop", "150"], "drop 150% is outside [0, 100]"),
    (["--listen", "0", "--to", "127.0.0.1:9", "--jitter", "-3"], "jitter -3 ms"),
    (["--listen", "0", "--to", "127.0.0.1:9", "--speedup", "0"], "speed-up 0"),
    (["--listen", "0", "--to", "no.such.host.invalid:9"], "--to no.such.host.invalid:9"),
    (["--listen", "0", "--to", "9"], "expected HOST:PORT"),
    (["--listen", "0", "--to", "127.0.0.1:9", "--outage", "5"], "argument --outage: '5': expected AT,FOR"),
])
def test_a_bad_option_is_one_line_and_exit_status_2(args, expected):
    done = run_cli(*args)
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("treehop-link: ") and expected in line, done.stderr


def test_a_taken_port_is_one_line_and_exit_status_2():
    blocker = udp_socket()
    try:
        done = run_cli("--listen", str(blocker.getsockname()[1]), "--to", "127.0.0.1:9")
    finally:
        blocker.close()
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert "UDP port not available" in line


def test_the_command_line_relays_shows_live_counts_and_stops_cleanly(ends):
    vehicle, ground, _ = ends
    probe = udp_socket()
    port = probe.getsockname()[1]
    probe.close()
    vehicle_host, vehicle_port = vehicle.getsockname()
    proc = subprocess.Popen([sys.executable, "-m", "gcs.linksim", "--listen", f"{LOCAL}:{port}", "--to",
                             f"{vehicle_host}:{vehicle_port}", "--delay", "1", "--seed", "3"], stderr=subprocess.PIPE)
    try:
        got = []
        deadline = time.monotonic() + 10
        while not got and time.monotonic() < deadline:
            ground.sendto(b"hello", (LOCAL, port))
            got = drain(vehicle, 0.2)
        time.sleep(0.6)  # long enough for the live line to be rewritten at least once more
    finally:
        proc.send_signal(signal.SIGTERM)
        _, raw = proc.communicate(timeout=10)
    err = raw.decode()
    assert proc.returncode == 0
    assert got and set(got) == {b"hello"}
    assert err.startswith(f"treehop-link: {LOCAL}:{port} <-> ")
    assert "\r" in err and "up " in err
    assert err.strip().split("\n")[-1].startswith("treehop-link: stopped; up 1>1 ")
