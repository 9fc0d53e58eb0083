"""The signing policy (autopilot/signing_gate.py) and the sender check on messages as the link decodes them."""

import os

os.environ["MAVLINK20"] = "1"

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.params import ParamStore
from autopilot.sender_check import SenderCheck
from autopilot.signing_gate import Rejection, SigningGate
from sim.mavlink.datagram import parse_datagram
from sim.mavlink.signing import DISABLED_KEY, SIGNING_EPOCH_UNIX_S, FrameSigner, SigningClock

pytestmark = pytest.mark.protocol

KEY = bytes(range(32))
NEW_KEY = bytes(range(100, 132))
NOW_S = SIGNING_EPOCH_UNIX_S + 4e8


def wall() -> float:
    return NOW_S


class Harness:
    def __init__(self, key: bytes | None = KEY, cfg: int = 1) -> None:
        self.store = ParamStore.default()
        self.store.set("MAV_SIGN_CFG", cfg)
        self.armed = False
        self.stored_keys: list[bytes | None] = []
        self.gate = SigningGate(self.store, SigningClock(wall), key, 1, lambda: self.armed, self.stored_keys.append)

    def admit(self, packet: bytes, secure: bool = False) -> bool:
        (msg,), bad = parse_datagram(packet)
        assert not bad
        return self.gate.admit(msg, secure, 0)


def packer(key: bytes | None, system: int = 255, link_id: int = 0) -> FrameSigner:
    return FrameSigner(mavlink.MAVLink(None, srcSystem=system, srcComponent=190), link_id, SigningClock(wall), key)


def arm() -> mavlink.MAVLink_message:
    return mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)


def heartbeat() -> mavlink.MAVLink_message:
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)


def setup(key: bytes) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_setup_signing_message(1, 1, key, 0)


def test_the_acceptance_matrix_on_a_link_that_requires_signing() -> None:
    h = Harness()
    good = packer(KEY)
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    signed = good.pack(arm())
    assert h.admit(signed)
    assert not h.admit(signed)                                    # byte-exact replay
    assert not h.admit(arm().pack(encoder))                       # unsigned
    assert not h.admit(arm().pack(encoder, force_mavlink1=True))  # MAVLink 1
    assert not h.admit(packer(NEW_KEY).pack(arm()))               # wrong key
    relinked = bytearray(good.pack(arm()))
    relinked[-13] ^= 1
    assert not h.admit(bytes(relinked))                           # another link id
    assert h.admit(heartbeat().pack(encoder))                     # the allowlist
    assert h.admit(mavlink.MAVLink_radio_status_message(0, 0, 0, 0, 0, 0, 0).pack(encoder))
    c = h.gate.counters
    assert (c.authenticated, c.badsig, c.rejected, c.unsigned_allowed) == (1, 3, 5, 2)
    assert c.rejected_by == {Rejection.REPLAYED: 1, Rejection.UNSIGNED: 1, Rejection.MAVLINK1: 1,
                             Rejection.BAD_SIGNATURE: 2, Rejection.STALE_STREAM: 0, Rejection.NO_KEY: 0}


def test_a_stale_new_stream_and_a_signed_frame_without_a_key_are_counted_apart() -> None:
    h = Harness()
    old = FrameSigner(mavlink.MAVLink(None, srcSystem=255, srcComponent=190), 3, SigningClock(lambda: NOW_S - 120), KEY)
    assert not h.admit(old.pack(arm()))
    no_key = Harness(key=None, cfg=2)
    assert not no_key.admit(packer(KEY).pack(arm()))
    assert h.gate.counters.rejected_by[Rejection.STALE_STREAM] == 1
    assert no_key.gate.counters.rejected_by[Rejection.NO_KEY] == 1 and no_key.gate.counters.badsig == 0
    assert "1 rejected (unsigned 0, MAVLink 1 0, no key to verify 1," in no_key.gate.counters.summary()


def test_what_each_setting_requires() -> None:
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    assert Harness(cfg=0).admit(arm().pack(encoder))
    assert Harness(cfg=1).admit(arm().pack(encoder), secure=True)   # the API link from this computer
    assert not Harness(cfg=2).admit(arm().pack(encoder), secure=True)
    assert Harness(key=None, cfg=1).admit(arm().pack(encoder))      # no key: signing off
    no_key_required = Harness(key=None, cfg=2)                      # required but no key: fails closed
    assert not no_key_required.admit(arm().pack(encoder))
    assert not no_key_required.admit(packer(KEY).pack(arm()))
    assert Harness(cfg=0).admit(packer(KEY).pack(arm()))
    assert not Harness(cfg=0).admit(packer(NEW_KEY).pack(arm()))   # a bad signature is never taken


def test_setup_signing_rules() -> None:
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    h = Harness(key=None)
    assert not h.admit(setup(NEW_KEY).pack(encoder))                # consumed, never forwarded
    assert h.gate.key is None and "needs the API link" in h.gate.drain_events()[0].text
    h.armed = True
    h.admit(setup(NEW_KEY).pack(encoder), secure=True)
    assert h.gate.key is None and "while armed" in h.gate.drain_events()[0].text
    h.armed = False
    h.admit(setup(NEW_KEY).pack(encoder), secure=True)
    assert h.gate.key == NEW_KEY and h.stored_keys == [NEW_KEY]
    h.gate.drain_events()
    h.admit(setup(DISABLED_KEY).pack(encoder), secure=True)         # unsigned: does not disable
    assert h.gate.key == NEW_KEY and "needs the current key" in h.gate.drain_events()[0].text
    assert not h.admit(packer(KEY).pack(setup(DISABLED_KEY)))        # signed with another key: dropped
    assert h.gate.key == NEW_KEY
    h.admit(packer(NEW_KEY).pack(setup(KEY)))                        # signed with the current key: any link
    assert h.gate.key == KEY
    h.admit(packer(KEY).pack(setup(DISABLED_KEY)))
    assert h.gate.key is None and h.stored_keys == [NEW_KEY, KEY, None]


def test_provisioning_on_the_secure_link_when_required_without_a_key() -> None:
    h = Harness(key=None, cfg=2)
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    h.admit(setup(KEY).pack(encoder), secure=True)
    assert h.gate.key == KEY


def test_the_sender_check() -> None:
    store = ParamStore.default()
    active = [False]
    check = SenderCheck(store, lambda: active[0])
    h = Harness(key=KEY, cfg=0)
    from_gcs = parse_datagram(heartbeat().pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190)))[0][0]
    from_77 = parse_datagram(heartbeat().pack(mavlink.MAVLink(None, srcSystem=77, srcComponent=190)))[0][0]
    assert check.controls(from_77) and check.feeds_link_timer(from_77)   # the default: any GCS
    store.set("MAV_GCS_SYSID", 255)
    assert not check.controls(from_77) and not check.feeds_link_timer(from_77) and check.refused == 1
    assert check.controls(from_gcs) and check.feeds_link_timer(from_gcs)
    active[0] = True  # a key is set: only authenticated heartbeats count
    h.gate.admit(from_gcs, False, 0)
    assert not check.feeds_link_timer(from_gcs)
    (signed,), _ = parse_datagram(packer(KEY).pack(heartbeat()))
    assert h.gate.admit(signed, False, 0) and check.feeds_link_timer(signed)
    assert check.heartbeats_ignored == 2  # the one from 77 and the unsigned one while a key is set
    assert check.summary() == "1 refused from other systems, 2 GCS heartbeats ignored"
