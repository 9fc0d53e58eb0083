"""The ground station's link to a vehicle in the same process, in lockstep: no sockets, no wall clock.

`recv(timeout_s)` runs the vehicle for `timeout_s` of simulated time (at least one physics step):
what the ground station sent is handed to the vehicle on its API link, as the autopilot's main loop
does, and what the vehicle sends on that link (or every link) comes back. Both directions are packed
into MAVLink 2 frames and each frame is parsed on its own, as over UDP, so the flight is the one the
wire carries, minus the wire's timing: simulated time only moves while the ground station waits, so
the same seed gives the same flight on any machine, however loaded.
"""

from __future__ import annotations

from autopilot.run_report import TRUTH_INTERVAL_US
from autopilot.vehicle import Vehicle
from gcs.link.connection import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from sim.mavlink import MavComponent, mavlink
from sim.mavlink.datagram import DatagramParser
from sim.quadrotor import PHYSICS_DT_US

API_LINK = 1  # the link MAVSDK and `treehop-gcs fly --spawn-autopilot` use (autopilot/main.py's numbering)


class _Outgoing:
    """The file object the ground station's encoder writes each packed frame to."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def write(self, packet: bytes) -> None:
        self.frames.append(bytes(packet))


class LockstepConnection:
    """A gcs Connection (send, recv) driving `vehicle`; the vehicle's true path every TRUTH_INTERVAL_US."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.now_us = vehicle.sim.time_us
        self._to_vehicle = _Outgoing()
        self.mav = mavlink.MAVLink(self._to_vehicle, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        self._vehicle_encoder = mavlink.MAVLink(None, srcSystem=vehicle.system_id,
                                                srcComponent=MavComponent.AUTOPILOT1)
        self._datagrams = DatagramParser()
        self.truth_times_us: list[int] = []
        self.truth_pos_ned_m: list[tuple[float, float, float]] = []
        self._next_truth_us = 0

    def send(self, message: mavlink.MAVLink_message) -> None:
        self.mav.send(message)

    def recv(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        received: list[mavlink.MAVLink_message] = []
        for _ in range(max(1, round(timeout_s * 1e6 / PHYSICS_DT_US))):
            self._deliver()
            self.vehicle.step(self.now_us)
            self._record_truth()
            self._collect(received)
            self.now_us += PHYSICS_DT_US
        return received

    def _deliver(self) -> None:
        frames, self._to_vehicle.frames = self._to_vehicle.frames, []
        for frame in frames:
            for message in self._parse(frame):
                self.vehicle.handle(API_LINK, message, self.now_us)

    def _collect(self, received: list[mavlink.MAVLink_message]) -> None:
        for link, message in self.vehicle.drain_outbox():
            if link is None or link == API_LINK:
                frame = message.pack(self._vehicle_encoder)
                self._vehicle_encoder.seq = (self._vehicle_encoder.seq + 1) % 256
                received.extend(self._parse(frame))

    def _parse(self, frame: bytes) -> list[mavlink.MAVLink_message]:
        messages, _ = self._datagrams.parse(frame)
        return messages

    def _record_truth(self) -> None:
        if self.now_us >= self._next_truth_us:
            self._next_truth_us = self.now_us + TRUTH_INTERVAL_US
            self.truth_times_us.append(self.now_us)
            self.truth_pos_ned_m.append(self.vehicle.sim.state.pos_ned_m)
