"""Scenario 23 over real UDP: with MAV_GCS_SYSID set to the ground station's system id, a second client with
another system id on the same link cannot arm, disarm, terminate, reboot, change the mode, write parameters or
upload missions (missions get MAV_MISSION_DENIED, the rest no answer), and its GCS heartbeats are not counted
for the data-link loss timer (the receiver's count in the exit line; the failsafe timer has its own tests)."""

import re

import pytest

from sim.mavlink import FlightMode, mavlink
from tests.autopilot_process import running_autopilot
from tests.sitl.signing_client import ARM, CLIENT_COMPONENT, CLIENT_SYSTEM, DISARM, RawClient, arm_command, params_file

INSTANCE = 144
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]
INTRUDER = 77
SPOOFED_HEARTBEATS = 5
NO_REPLY_S = 0.5


def command(system_id: int, cmd: int, *params: float) -> mavlink.MAVLink_command_long_message:
    return mavlink.MAVLink_command_long_message(system_id, 1, cmd, 0, *params, *[0.0] * (7 - len(params)))


def test_another_system_id_changes_nothing_and_does_not_feed_the_link_timer(tmp_path) -> None:
    args = ("--params", str(params_file(tmp_path / "gcs.params", MAV_GCS_SYSID=CLIENT_SYSTEM)))
    with running_autopilot(INSTANCE, None, None, speedup=10, extra_args=args) as ap:
        gcs, intruder = RawClient(ap), RawClient(ap, bind_port=0)
        ours = mavlink.MAVLink(None, srcSystem=CLIENT_SYSTEM, srcComponent=CLIENT_COMPONENT)
        theirs = mavlink.MAVLink(None, srcSystem=INTRUDER, srcComponent=CLIENT_COMPONENT)
        gcs_heartbeat = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                          0, 0, 0, 3)
        for _ in range(SPOOFED_HEARTBEATS):
            intruder.send(gcs_heartbeat.pack(theirs))
        gcs.send(gcs_heartbeat.pack(ours))
        refused = 0
        for cmd in (arm_command(ap.system_id, ARM), command(ap.system_id, mavlink.MAV_CMD_DO_FLIGHTTERMINATION, 1),
                    command(ap.system_id, mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)):
            assert intruder.ack(cmd.pack(theirs), cmd.command, NO_REPLY_S) is None, cmd
            refused += 1
        intruder.send(mavlink.MAVLink_param_set_message(ap.system_id, 1, b"MIS_TAKEOFF_ALT", 7.0,
                                                        mavlink.MAV_PARAM_TYPE_REAL32).pack(theirs))
        intruder.send(mavlink.MAVLink_mission_count_message(ap.system_id, 1, 3, 0).pack(theirs))
        denied = intruder.wait_for(lambda m: m.get_type() == "MISSION_ACK")
        assert denied is not None and denied.type == mavlink.MAV_MISSION_DENIED
        refused += 2
        gcs.send(mavlink.MAVLink_param_request_read_message(ap.system_id, 1, b"MIS_TAKEOFF_ALT", -1).pack(ours))
        value = gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "MIS_TAKEOFF_ALT")
        assert value is not None and value.param_value == 2.5, "the intruder's PARAM_SET took effect"
        assert gcs.ack(arm_command(ap.system_id, ARM).pack(ours)) == mavlink.MAV_RESULT_ACCEPTED  # the GCS may
        loiter = FlightMode.LOITER.custom_mode
        for msg in (arm_command(ap.system_id, DISARM), command(ap.system_id, mavlink.MAV_CMD_DO_FLIGHTTERMINATION, 1),
                    mavlink.MAVLink_set_mode_message(ap.system_id, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, loiter)):
            intruder.send(msg.pack(theirs))  # least of all while armed
            refused += 1
        assert gcs.armed(), "the intruder disarmed or terminated the vehicle"
        assert gcs.ack(arm_command(ap.system_id, DISARM).pack(ours)) == mavlink.MAV_RESULT_ACCEPTED
        gcs.close()
        intruder.close()
        summary = re.search(r"(\d+) refused from other systems, (\d+) GCS heartbeats ignored", ap.stop())
    assert summary is not None
    assert (int(summary.group(1)), int(summary.group(2))) == (refused, SPOOFED_HEARTBEATS)
