"""Scenarios 20-22 over real UDP against the autopilot process: the signing acceptance matrix, timestamp
poisoning and the timestamp across kill -9, SETUP_SIGNING hygiene (and the key in no file of the run)."""

import os
import signal
import socket
import struct
import time

import pytest

from autopilot.signing_gate import Rejection
from autopilot.state_dir import SIGNING_FILE, SigningState, StateDir
from sim.mavlink import mavlink
from sim.mavlink.signing import DISABLED_KEY, signed_frame, signing_timestamp
from tests.autopilot_process import running_autopilot, start_autopilot
from tests.rrd_reader import read_component
from tests.sitl.signing_client import ARM, DISARM, RawClient, arm_command, exit_counters, params_file, signer

pytestmark = pytest.mark.sitl

MATRIX_INSTANCE, POISON_INSTANCE, SETUP_INSTANCE = 140, 141, 142
KEY = bytes(range(7, 39))
WRONG_KEY = bytes(range(50, 82))
MAVSDK_LIKE = ("--speedup", "5")


@pytest.mark.instances(MATRIX_INSTANCE)
def test_acceptance_matrix(tmp_path) -> None:
    """Scenario 20: with a key and MAV_SIGN_CFG 2 only validly signed frames and the allowlist pass."""
    key_file = tmp_path / "key"
    key_file.write_text(KEY.hex())
    args = ("--signing-key", str(key_file), "--params", str(params_file(tmp_path / "p.params", MAV_SIGN_CFG=2)))
    with running_autopilot(MATRIX_INSTANCE, None, None, speedup=5, run_dir=tmp_path / "run", extra_args=args) as ap:
        client = RawClient(ap)
        good = signer(KEY)
        plain = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
        arm = arm_command(ap.system_id, ARM)
        assert client.ack(arm.pack(plain)) is None, "unsigned ARM"
        assert client.ack(arm.pack(plain, force_mavlink1=True)) is None, "MAVLink 1 ARM"
        assert client.ack(signer(WRONG_KEY).pack(arm)) is None, "wrong key"
        stale = signer(KEY, link_id=9, wall_clock_s=lambda: time.time() - 120.0)
        assert client.ack(stale.pack(arm)) is None, "a new stream two minutes old"
        relinked = bytearray(good.pack(arm))
        relinked[-13] ^= 0x20
        assert client.ack(bytes(relinked)) is None, "a valid frame with another link id"
        unknown = bytes([0xFD, 4, 1, 0, 0, 245, 190, 0xDE, 0xBC, 0x0A, 1, 2, 3, 4, 0, 0]) + bytes(13)
        client.send(unknown)
        assert not client.armed()
        client.send(mavlink.MAVLink_radio_status_message(1, 1, 1, 1, 1, 0, 0).pack(plain))
        client.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(plain))
        accepted = good.pack(arm)
        assert client.ack(accepted) == mavlink.MAV_RESULT_ACCEPTED, "validly signed ARM"
        assert client.armed()
        assert client.ack(good.pack(arm_command(ap.system_id, DISARM))) == mavlink.MAV_RESULT_ACCEPTED
        assert client.ack(accepted) is None, "byte-exact replay of the accepted ARM"
        assert not client.armed()
        heard = client.wait_for(lambda m: m.get_type() == "HEARTBEAT")
        assert signed_frame(bytes(heard.get_msgbuf())) is not None, "the vehicle signs what it sends"
        client.close()
        counters = exit_counters(ap.stop())
    assert counters["authenticated"] == 2 and counters["unsigned_allowed"] >= 2
    assert counters["badsig"] == 4  # wrong key, stale stream, other link id, replay
    assert counters["rejected"] == 6  # those four, the unsigned and the MAVLink 1 ARM
    by_reason = {reason.value: counters[reason.value] for reason in Rejection}
    assert by_reason == {"unsigned": 1, "MAVLink 1": 1, "no key to verify": 0, "bad signature": 2, "replayed": 1,
                         "stale stream": 1}
    _, rows = read_component(tmp_path / "run" / "autopilot.rrd", "/autopilot/signing", "Scalars:scalars")
    assert list(rows[-1][2:]) == [float(n) for n in by_reason.values()]  # the .rrd's last count, as at exit


@pytest.mark.instances(POISON_INSTANCE)
def test_timestamp_poisoning_and_the_timestamp_across_kill_9(tmp_path) -> None:
    """Scenario 21."""
    key_file = tmp_path / "key"
    key_file.write_bytes(KEY)
    state_dir = tmp_path / "state"
    args = ("--signing-key", str(key_file), "--state-dir", str(state_dir), *MAVSDK_LIKE)
    ap = start_autopilot(POISON_INSTANCE, None, None, speedup=5, extra_args=args)
    try:
        client = RawClient(ap)
        genuine = signer(KEY)
        assert client.ack(genuine.pack(arm_command(ap.system_id, ARM))) == mavlink.MAV_RESULT_ACCEPTED
        forged = signer(WRONG_KEY, wall_clock_s=lambda: time.time() + 1e9 / 1e5)  # ts + 1e9 on the same stream
        assert client.ack(forged.pack(arm_command(ap.system_id, DISARM))) is None
        assert client.ack(genuine.pack(arm_command(ap.system_id, DISARM))) == mavlink.MAV_RESULT_ACCEPTED
        last_seen = max(signed_frame(d).timestamp for d in client.datagrams if signed_frame(d) is not None)
        assert last_seen < signing_timestamp(time.time() + 10.0), "the forged timestamp moved the vehicle's clock"
        client.close()
    finally:
        os.kill(ap.proc.pid, signal.SIGKILL)
        ap.proc.wait()
    stored = StateDir(state_dir).load_signing().timestamp
    assert stored > 0
    # The stored timestamp an hour ahead of the wall clock (a clock that was reset): start from max(clock, stored).
    ahead = signing_timestamp(time.time() + 3600.0)
    StateDir(state_dir).save_signing(SigningState(None, ahead))
    with running_autopilot(POISON_INSTANCE, None, None, speedup=5, extra_args=args) as ap:
        client = RawClient(ap)
        client.messages(0.5)
        stamps = [signed_frame(d).timestamp for d in client.datagrams if signed_frame(d) is not None]
        assert stamps and min(stamps) > ahead > last_seen
        assert stamps == sorted(stamps)
        client.close()
    assert StateDir(state_dir).load_signing().timestamp >= max(stamps)  # written on a clean exit too


@pytest.mark.instances(SETUP_INSTANCE)
def test_setup_signing_hygiene(tmp_path) -> None:
    """Scenario 22: fail closed without a key; provisioning only on the secure link or signed; never while
    armed; an all-zero key disables only when signed; never forwarded; the key in no file of the run."""
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    out.bind(("127.0.0.1", 0))
    out.settimeout(0.05)
    run_dir = tmp_path / "run"
    args = ("--params", str(params_file(tmp_path / "p.params", MAV_SIGN_CFG=2)), "--state-dir", str(tmp_path / "state"),
            "--out", f"udp:127.0.0.1:{out.getsockname()[1]}")
    with running_autopilot(SETUP_INSTANCE, None, None, speedup=5, run_dir=run_dir, extra_args=args) as ap:
        client = RawClient(ap)
        plain = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
        arm, disarm = arm_command(ap.system_id, ARM), arm_command(ap.system_id, DISARM)
        assert client.ack(arm.pack(plain)) is None, "signing required without a key must fail closed"
        setup = mavlink.MAVLink_setup_signing_message(ap.system_id, 1, KEY, 0)
        gcs_side = RawClient(ap, bind_port=0, dest_port=ap.gcs_port)
        gcs_side.send(setup.pack(plain))  # the GCS link is not the secure link; with MAV_SIGN_CFG 2 it is dropped
        assert client.ack(signer(KEY).pack(arm)) is None
        assert client.statustext(setup.pack(plain), "new key set") is not None  # the API link from this computer
        good = signer(KEY)
        assert client.ack(good.pack(arm)) == mavlink.MAV_RESULT_ACCEPTED
        assert client.statustext(good.pack(mavlink.MAVLink_setup_signing_message(ap.system_id, 1, WRONG_KEY, 0)),
                                 "while armed") is not None
        assert client.ack(good.pack(disarm)) == mavlink.MAV_RESULT_ACCEPTED
        zero = mavlink.MAVLink_setup_signing_message(ap.system_id, 1, DISABLED_KEY, 0)
        assert client.statustext(zero.pack(plain), "needs the current key") is not None
        assert client.ack(good.pack(arm)) == mavlink.MAV_RESULT_ACCEPTED  # still the same key
        assert client.ack(good.pack(disarm)) == mavlink.MAV_RESULT_ACCEPTED
        client.send(good.pack(mavlink.MAVLink_param_request_list_message(ap.system_id, 1)))
        params = [m for m in client.messages(3.0) if m.get_type() == "PARAM_VALUE"]
        assert len({m.param_index for m in params}) == params[0].param_count
        assert client.statustext(good.pack(zero), "disabled") is not None
        assert client.ack(good.pack(arm)) is None, "disabled with MAV_SIGN_CFG 2: fails closed again"
        forwarded = []
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            try:
                forwarded.append(out.recv(65535))
            except TimeoutError:
                continue
        client.close()
        gcs_side.close()
    heard = client.datagrams + gcs_side.datagrams + forwarded
    assert len(forwarded) > 10 and not any(parse_id(d) == mavlink.MAVLINK_MSG_ID_SETUP_SIGNING for d in heard)
    written = [p for p in run_dir.rglob("*") if p.is_file()]
    assert {p.name for p in written} >= {"flight.tlog", "autopilot.rrd"}
    for data in [p.read_bytes() for p in written] + heard:
        for form in (KEY, KEY.hex().encode(), KEY.hex().upper().encode(), KEY[:16]):
            assert form not in data
    assert (tmp_path / "state" / SIGNING_FILE).read_bytes()[:32] == DISABLED_KEY  # disabled: no key kept


def parse_id(datagram: bytes) -> int | None:
    if len(datagram) >= 10 and datagram[0] == 0xFD:
        return datagram[7] | datagram[8] << 8 | datagram[9] << 16
    return struct.unpack_from("B", datagram, 5)[0] if len(datagram) >= 6 else None
