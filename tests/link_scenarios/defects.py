"""Scenarios from issue 15's findings (each a defect the autopilot once had), in the suite and the soak.

Each states the requirement as the issue does and fails with the measured figure if the defect returns.
"""

import math

from pymavlink.dialects.v20 import common as mavlink

from sim.geodesy import DEFAULT_HOME, LocalProjection
from tests.link_process import LinkClient
from tests.link_scenarios.mission import MISSION, every, upload

M = mavlink
FLIGHT_ITEMS = 10
AFTER_DISARM_S = 3.0
_PROJECTION = LocalProjection(*DEFAULT_HOME)


def _flight_mission(target) -> list:
    """Takeoff where it stands, eight waypoints 1.5 m apart at 2 m east, 1 m south of it (clear of the cube), land."""
    items = [M.MAVLink_mission_item_int_message(*target, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_TAKEOFF,
                                                1, 1, 0, 0, 0, math.nan, 0, 0, 2.0, MISSION)]
    for k in range(1, FLIGHT_ITEMS - 1):
        # home is the start (ENU 5, 5): 1 m south of it, clear of the cube at ENU [8, 8]-[10, 10]
        lat, lon, _ = _PROJECTION.to_global(-1.0, 1.5 * k, 0.0)
        items.append(M.MAVLink_mission_item_int_message(
            *target, k, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0.5, 0, math.nan,
            round(lat * 1e7), round(lon * 1e7), 2.0, MISSION))
    items.append(M.MAVLink_mission_item_int_message(*target, FLIGHT_ITEMS - 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                    M.MAV_CMD_NAV_LAND, 0, 1, 0, 0, 0, math.nan, 0, 0, 0.0, MISSION))
    return items


def _command(client: LinkClient, target, command: int, *params: float) -> int:
    msg = M.MAVLink_command_long_message(*target, command, 0, *(list(params) + [0.0] * (7 - len(params))))
    ack = client.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, sim_timeout_s=5.0,
                          poke=every(client, 0.5, msg))
    assert ack is not None, f"command {command} was never acknowledged"
    return ack.result


def reached_under_loss(client: LinkClient, target, seed: int) -> dict:
    """Scenario 25: during a 10-item mission under LP(20, 25) the gcs hears MISSION_ITEM_REACHED for every item."""
    result, _, _ = upload(client, target, _flight_mission(target))
    assert result == M.MAV_MISSION_ACCEPTED, f"the flight mission was answered {result}"
    assert _command(client, target, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert _command(client, target, M.MAV_CMD_MISSION_START, 0, FLIGHT_ITEMS - 1) == M.MAV_RESULT_ACCEPTED
    reached: set[int] = set()
    currents = 0
    heartbeat = every(client, 0.5, M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    disarmed = None
    started = client.sim_time_s
    # Listening goes on a while after the disarm: the land item's REACHED and its repeats come at touchdown.
    while (disarmed is None or client.sim_time_s - disarmed < AFTER_DISARM_S) and client.sim_time_s - started < 90.0:
        msg = client.wait_for(lambda m: m.get_type() in ("MISSION_ITEM_REACHED", "HEARTBEAT", "MISSION_CURRENT"),
                              sim_timeout_s=5.0, poke=heartbeat)
        if msg is None:
            continue
        if msg.get_type() == "MISSION_CURRENT":
            currents += 1
        elif msg.get_type() == "MISSION_ITEM_REACHED":
            reached.add(msg.seq)
        elif disarmed is None and msg.get_srcSystem() == target[0] and client.sim_time_s - started > 5.0 \
                and not msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
            disarmed = client.sim_time_s
    assert disarmed is not None, "the mission did not end with a landing and disarm within 90 s"
    missing = sorted(set(range(FLIGHT_ITEMS)) - reached)
    assert not missing, f"MISSION_ITEM_REACHED never arrived for items {missing} of {FLIGHT_ITEMS}"
    # PX4 streams MISSION_CURRENT at 1 Hz (and on each change); 80 % of them cross LP(20, 25).
    current_per_s = currents / (client.sim_time_s - started)
    assert current_per_s >= 0.8 * 0.9 * 0.8, f"MISSION_CURRENT reached the ground {current_per_s:.2f} times a second"
    return {"reached": len(reached), "current_per_s": round(current_per_s, 2)}


def request_message_retransmit(client: LinkClient, target, seed: int) -> dict:
    """A REQUEST_MESSAGE(AUTOPILOT_VERSION) sent, then retransmitted with confirmation 1, runs once (one reply)."""
    for confirmation in (0, 1):
        client.send(M.MAVLink_command_long_message(*target, M.MAV_CMD_REQUEST_MESSAGE, confirmation,
                                                   M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0))
    versions = 0
    while client.wait_for(lambda m: m.get_type() == "AUTOPILOT_VERSION", sim_timeout_s=2.0) is not None:
        versions += 1
    assert versions == 1, f"a retransmitted REQUEST_MESSAGE produced {versions} AUTOPILOT_VERSION"
    return {"versions": versions}


def loiter_time_nan(client: LinkClient, target, seed: int) -> dict:
    """NAV_LOITER_TIME with param1 NaN ("unset") is ACCEPTED, as PX4's param validation test expects."""
    lat, lon, _ = _PROJECTION.to_global(4.0, 8.0, 0.0)
    item = M.MAVLink_mission_item_int_message(*target, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                              M.MAV_CMD_NAV_LOITER_TIME, 1, 1, math.nan, 0, 0, math.nan,
                                              round(lat * 1e7), round(lon * 1e7), 2.0, MISSION)
    result, _, _ = upload(client, target, [item])
    assert result == M.MAV_MISSION_ACCEPTED, f"NAV_LOITER_TIME with param1 NaN was answered {result}"
    return {"result": result}


def timesync(client: LinkClient, target, seed: int) -> dict:
    """TIMESYNC (tc1 = 0) is answered with tc1 set and ts1 echoed, and SYSTEM_TIME is streamed, as PX4 does."""
    ts1 = 1_000_000_007 + seed
    answer = client.wait_for(lambda m: m.get_type() == "TIMESYNC" and m.ts1 == ts1, sim_timeout_s=3.0,
                             poke=every(client, 0.25, M.MAVLink_timesync_message(0, ts1)))
    assert answer is not None and answer.tc1 != 0, "no TIMESYNC answer"
    system_time = client.wait_for(lambda m: m.get_type() == "SYSTEM_TIME", sim_timeout_s=5.0)
    assert system_time is not None, "no SYSTEM_TIME in 5 s"
    return {"tc1": answer.tc1}
