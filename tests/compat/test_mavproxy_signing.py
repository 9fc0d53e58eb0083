"""MAVProxy's signing module against the autopilot on its API link with MAV_SIGN_CFG 2 (signing required
everywhere): unsigned commands are dropped until `signing setup` provisions a key; then MAVProxy's signed
commands act and it accepts the vehicle's signed telemetry (the vehicle's STATUSTEXT, its ARMED heartbeat);
with another key (`signing key`) it is refused again; `signing setup` signed with the current key rotates it."""

import pytest

from tests.autopilot_process import running_autopilot
from tests.compat.mavproxy_console import mavproxy
from tests.sitl.signing_client import exit_counters, params_file

INSTANCE = 145
pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]
ARM_ACCEPTED = r"COMPONENT_ARM_DISARM: ACCEPTED"
ARMED, DISARMED = r"(?<!DIS)ARMED\b", r"DISARMED\b"
"""What MAVProxy prints when a heartbeat shows the change."""
REFUSED_WAIT_S = 2.0
"""MAVProxy prints an ACK as soon as one comes; a dropped command shows as none within this much wall time."""


def test_mavproxy_signing_setup_key_and_rotation(tmp_path) -> None:
    required = params_file(tmp_path / "sign.params", MAV_SIGN_CFG=2)
    args = ("--params", str(required), "--state-dir", str(tmp_path / "state"))
    with running_autopilot(INSTANCE, None, None, speedup=10, extra_args=args) as ap:
        with mavproxy(f"udpin:127.0.0.1:{ap.api_client_port}", tmp_path, "--default-modules=signing,arm") as console:
            console.expect(rf"Detected vehicle {ap.system_id}:1")
            console.send("arm throttle")
            console.never(ARM_ACCEPTED, REFUSED_WAIT_S)  # required and no key: fails closed
            console.send("signing setup firstpass")
            console.expect(r"Signing: new key set")  # signed with the new key, verified by MAVProxy
            console.send("arm throttle")
            console.expect(ARM_ACCEPTED)
            console.expect(ARMED)  # the armed heartbeat, signed with the new key
            console.send("disarm")
            console.expect(DISARMED)
            console.send("signing key wrong")
            console.send("arm throttle")
            console.never(ARM_ACCEPTED, REFUSED_WAIT_S)
            console.send("signing key firstpass")
            console.send("signing setup second")  # signed with the current key: taken on any link
            console.expect(r"Signing: new key set")
            console.send("arm throttle")
            console.expect(ARM_ACCEPTED)
            console.expect(ARMED)
            console.send("disarm")
            console.expect(DISARMED)
        counters = exit_counters(ap.stop())
    assert counters["unsigned"] >= 1 and counters["bad signature"] >= 1
    assert counters["authenticated"] >= 5  # the two ARMs, two DISARMs and the rotation, signed by MAVProxy
