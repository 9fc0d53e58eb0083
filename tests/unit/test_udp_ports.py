"""The suite's scheduling rule: tests whose UDP ports meet share one xdist group; an undeclared instance fails."""

from dataclasses import dataclass

import pytest

from sim.mavlink.ports import GCS_REMOTE_PORT
from tests import udp_ports

pytestmark = pytest.mark.unit


@dataclass
class FakeItem:
    nodeid: str
    marks: tuple = ()

    def iter_markers(self, name: str):
        return (mark for mark in self.marks if mark.name == name)


def item(nodeid: str, *instances: int, ports: tuple[int, ...] = ()) -> FakeItem:
    return FakeItem(nodeid, (pytest.mark.instances(*instances, ports=ports).mark,))


def test_instances_forty_apart_share_a_port_and_a_group() -> None:
    # instance 43's API client port 14583 is instance 3's API port
    groups = udp_ports.port_groups([item("a", 3), item("b", 43), item("c", 4), FakeItem("unit")])
    assert groups["a"] == groups["b"] != groups["c"]
    assert "unit" not in groups


def test_groups_join_through_a_shared_member() -> None:
    groups = udp_ports.port_groups([item("a", 3), item("b", 43, 44), item("c", 84), item("d", 5)])
    assert groups["a"] == groups["b"] == groups["c"] != groups["d"]


def test_instance_ten_meets_every_listener_on_the_gcs_port() -> None:
    groups = udp_ports.port_groups([item("plain fly", 75, ports=(GCS_REMOTE_PORT,)), item("ten", 10), item("x", 11)])
    assert groups["plain fly"] == groups["ten"] == f"udp-{GCS_REMOTE_PORT}" != groups["x"]


def test_an_undeclared_instance_or_port_fails_the_test(monkeypatch) -> None:
    monkeypatch.setattr(udp_ports, "_running", [("t", udp_ports.instance_ports(12))])
    udp_ports.claim_instance(12)
    with pytest.raises(AssertionError, match=r"instance 13 but does not declare it: add @pytest.mark.instances\(13\)"):
        udp_ports.claim_instance(13)
    with pytest.raises(AssertionError, match="UDP port 14550"):
        udp_ports.claim_port(GCS_REMOTE_PORT)


def test_outside_a_test_nothing_is_checked(monkeypatch) -> None:
    monkeypatch.setattr(udp_ports, "_running", [])
    udp_ports.claim_instance(13)  # tools/ start autopilots through the same helpers

