"""The uploaded geofence and rally points over real UDP, across restarts of one instance at 20x: fence and rally
uploads are kept in the state folder and downloadable after the next start, --reset-params clears them, and a
mission with an item beyond GF_MAX_HOR_DIST is refused at upload with MAV_MISSION_ERROR and a STATUSTEXT naming
the item and the limit."""

import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import MavCmd, MavFrame, MavMissionType
from tests.autopilot_process import running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR
from tests.sitl.test_failsafes_sitl import START, Session

M = mavlink
INSTANCE = 160
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
SQUARE_NE_M = [(-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)]
RALLY_NE_M = [(5.0, 5.0), (-5.0, 8.0)]


def started(ap) -> Session:
    s = Session(ap)
    assert s.pump(5.0, until=lambda: s.home is not None and bool(s.modes))
    return s


def download(s: Session, mission_type: int) -> list:
    """The stored items of one mission type, each re-requested until it arrives (a lossless local link)."""
    s.mav.mav.mission_request_list_send(s.ap.system_id, 1, mission_type)
    count = s.mav.recv_match(type="MISSION_COUNT", blocking=True, timeout=3.0)
    assert count is not None and count.mission_type == mission_type
    items = []
    for seq in range(count.count):
        s.mav.mav.mission_request_int_send(s.ap.system_id, 1, seq, mission_type)
        item = s.mav.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=3.0)
        assert item is not None and item.seq == seq
        items.append(item)
    return items


def upload(s: Session, mission_type: int, count: int, send_item) -> int:
    """`count` items of one mission type, `send_item(seq)` answering each request; the final MISSION_ACK's result."""
    s.mav.mav.mission_count_send(s.ap.system_id, 1, count, mission_type)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        msg = s.mav.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            s.texts.append((s.time_ms, msg.text))
        elif msg.get_type() == "MISSION_ACK":
            return msg.type
        else:
            send_item(msg.seq)
    raise AssertionError("no MISSION_ACK")


def upload_mission(s: Session, north_m: list[float]) -> int:
    """Waypoints north of home at 5 m."""
    def send_item(seq: int) -> None:
        x, y = s.global_point(north_m[seq])
        s.mav.mav.mission_item_int_send(s.ap.system_id, 1, seq, MavFrame.GLOBAL_RELATIVE_ALT_INT, MavCmd.NAV_WAYPOINT,
                                        0, 1, 0, 0.5, 0, float("nan"), x, y, 5.0, MavMissionType.MISSION)
    return upload(s, MavMissionType.MISSION, len(north_m), send_item)


def upload_rally(s: Session, points_ne_m: list[tuple[float, float]]) -> int:
    """Safe points at these offsets from home, 10 m up."""
    def send_item(seq: int) -> None:
        x, y = s.global_point(*points_ne_m[seq])
        s.mav.mav.mission_item_int_send(s.ap.system_id, 1, seq, MavFrame.GLOBAL_RELATIVE_ALT_INT,
                                        MavCmd.NAV_RALLY_POINT, 0, 1, 0, 0, 0, 0, x, y, 10.0, MavMissionType.RALLY)
    return upload(s, MavMissionType.RALLY, len(points_ne_m), send_item)


def test_fence_and_rally_survive_a_restart_and_a_mission_beyond_the_fence_is_refused_at_upload(tmp_path):
    state = ["--state-dir", str(tmp_path / "state")]
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=20, extra_args=state) as ap:
        s = started(ap)
        assert s.upload_fence(SQUARE_NE_M) == [M.MAV_MISSION_ACCEPTED]
        uploaded = [(i.x, i.y, i.command) for i in download(s, MavMissionType.FENCE)]
        assert upload_rally(s, RALLY_NE_M) == M.MAV_MISSION_ACCEPTED
        rally = [(i.x, i.y, i.z, i.command) for i in download(s, MavMissionType.RALLY)]
        s.set_param("GF_MAX_HOR_DIST", 20.0, integer=False)
        assert upload_mission(s, [3.0, 6.0]) == M.MAV_MISSION_ACCEPTED
        assert upload_mission(s, [3.0, 6.0, 25.0]) == M.MAV_MISSION_ERROR
        assert s.pump(1.0, until=lambda: s.has_text("Mission rejected: Mission item 2 outside geofence"))
        assert len(download(s, MavMissionType.MISSION)) == 2  # the accepted mission stays
    assert (tmp_path / "state" / "fence.bin").exists() and (tmp_path / "state" / "rally.bin").exists()

    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=20, extra_args=state) as ap:
        s = started(ap)
        assert [(i.x, i.y, i.command) for i in download(s, MavMissionType.FENCE)] == uploaded
        assert len(uploaded) == len(SQUARE_NE_M)
        assert [(i.x, i.y, i.z, i.command) for i in download(s, MavMissionType.RALLY)] == rally
        assert len(rally) == len(RALLY_NE_M)
        assert "state folder" not in ap.stderr()

    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=20, extra_args=[*state, "--reset-params"]) as ap:
        s = started(ap)
        assert download(s, MavMissionType.FENCE) == []
        assert download(s, MavMissionType.RALLY) == []
        assert download(s, MavMissionType.MISSION) == []
