"""The key appears in no file a signed run writes: `treehop-gcs fly --signing-key` spawns its autopilot with the
key, both sign everything; every file of the run folder and the state folder beside it, and both processes'
output, is searched for the key as bytes, as hex and as half of either. flight.tlog holds no signature (the
signing specification asks logs to strip them), and the autopilot authenticated the ground station's frames."""

import re
import subprocess

import pytest
from pymavlink import mavutil

from sim.mavlink.signing import signed_frame
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 147
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]
KEY = bytes(range(90, 122))


def key_forms() -> list[bytes]:
    forms = []
    for text in (KEY, KEY.hex().encode(), KEY.hex().upper().encode()):
        forms += [text, text[: len(text) // 2], text[len(text) // 2:]]
    return forms


def test_a_signed_flight_writes_the_key_nowhere(tmp_path) -> None:
    key_file = tmp_path / "secret" / "vehicle.key"
    key_file.parent.mkdir()
    key_file.write_text(KEY.hex() + "\n")
    run_dir = tmp_path / "runs" / "signed"
    result = subprocess.run(fly_argv(SHIPPED_MAPS_DIR / "open.txt", run_dir, INSTANCE, "--signing-key", str(key_file)),
                            cwd=PROJECT_ROOT, capture_output=True, timeout=240, env=FLIGHT_ENV)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    written = [p for p in (tmp_path / "runs").rglob("*") if p.is_file()]
    names = {p.relative_to(tmp_path / "runs").as_posix() for p in written}
    assert {"signed/flight.tlog", "signed/autopilot.rrd", "signed/gcs.rrd", "signed/summary.json",
            f"state/instance-{INSTANCE}/mavlink-signing.bin"} <= names, names
    for data in [p.read_bytes() for p in written] + [result.stdout, result.stderr]:
        for form in key_forms():
            assert form not in data
    log = mavutil.mavlink_connection(str(run_dir / "flight.tlog"), dialect="common")
    frames = 0
    while (msg := log.recv_msg()) is not None:
        frames += 1
        assert signed_frame(bytes(msg.get_msgbuf())) is None, f"a signed {msg.get_type()} in flight.tlog"
    assert frames > 1000
    # The autopilot's exit line: it verified the ground station's frames with the key, so the run was signed.
    authenticated = re.search(r"signing on: (\d+) authenticated", (run_dir / "autopilot.log").read_text())
    assert authenticated is not None and int(authenticated.group(1)) > 100
