"""MAVProxy 1.8 drives the real autopilot process on its GCS link: connects, completes the parameter
download, reads and writes a parameter, arms and takes off with its own commands."""

import pytest

from tests.autopilot_process import running_autopilot
from tests.compat.mavproxy_console import mavproxy
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 17
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


def test_mavproxy_downloads_parameters_arms_and_takes_off(tmp_path):
    with running_autopilot(INSTANCE, OPEN_MAP, (5.0, 5.0, 1.5), speedup=5) as ap:
        # MAVProxy parses in Python: the GCS link's rates (PX4 SITL's) at speed-up 5 are what it keeps up with.
        with mavproxy(f"udpout:127.0.0.1:{ap.gcs_port}", tmp_path) as console:
            console.expect(rf"Detected vehicle {ap.system_id}:1")
            count = int(console.expect(r"Received (\d+) parameters").group(1))
            console.send("param show MIS_TAKEOFF_ALT")
            assert float(console.expect(r"MIS_TAKEOFF_ALT\s+([-\d.]+)").group(1)) == 2.5
            console.send("param set COM_DISARM_PRFLT 0")
            assert console.show_until("COM_DISARM_PRFLT", 0.0)
            console.send("arm throttle")
            # Each command's ACK, or the heartbeat that shows it taken: on a busy machine MAVProxy's socket buffer
            # overflows now and then (at 5x the GCS link carries ~1000 messages a second), and the kernel drops the
            # datagram that held the ACK.
            console.expect(r"COMPONENT_ARM_DISARM: ACCEPTED|> ARMED$")
            console.send("takeoff 2")
            console.expect(r"NAV_TAKEOFF: ACCEPTED|Mode TAKEOFF$")
            console.expect(r"Takeoff complete, holding", timeout_s=20)
            console.send("status GLOBAL_POSITION_INT")
            relative_mm = int(console.expect(r"GLOBAL_POSITION_INT \{.*relative_alt : (-?\d+)").group(1))
    assert count > 50
    assert relative_mm == pytest.approx(2000, abs=250)
