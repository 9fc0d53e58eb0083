"""The ground station's MAVLink 2 connection over UDP, with an optional .tlog of both directions.

Each datagram is parsed on its own (sim.mavlink.datagram, as the autopilot's links parse), so a
broken frame never costs the next datagram. URLs follow pymavlink's spelling:
`udpin:HOST:PORT` (listen, answer the vehicle that talks; what QGC does on 14550) and
`udpout:HOST:PORT` (send to a known address). With a signing key every message sent is signed
(MAVLink 2 signing, timestamps from the wall clock, one higher per message).
"""

import os

os.environ.setdefault("MAVLINK20", "1")

import select
import socket
import struct
import time
from dataclasses import dataclass
from typing import BinaryIO

from sim.errors import UserError
from sim.mavlink import MavComponent, mavlink
from sim.mavlink.datagram import DatagramParser
from sim.mavlink.signing import signing_timestamp, without_signature

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = MavComponent.MISSIONPLANNER
_DATAGRAM_MAX_BYTES = 65535
RECEIVE_BUFFER_BYTES = 1024 * 1024


@dataclass(frozen=True, slots=True)
class LinkUrl:
    """A parsed `udpin:` or `udpout:` URL."""

    listen: bool
    host: str
    port: int

    @staticmethod
    def parse(url: str) -> "LinkUrl":
        scheme, _, rest = url.partition(":")
        host, _, port_text = rest.rpartition(":")
        if scheme not in ("udpin", "udpout", "udp") or not host or not port_text.isdigit():
            raise UserError(f"--connect {url!r}: expected udpin:HOST:PORT or udpout:HOST:PORT")
        return LinkUrl(listen=scheme != "udpout", host=host, port=int(port_text))


class _DatagramSink:
    """The file object pymavlink's encoder writes to: each packed message becomes one datagram."""

    def __init__(self, connection: "GcsConnection") -> None:
        self._connection = connection

    def write(self, packet: bytes) -> None:
        self._connection.send_packet(packet)


class GcsConnection:
    """A UDP MAVLink endpoint for the ground station.

    `recv(timeout_s)` returns the messages of the datagrams that arrived; `mav` is the encoder
    (`connection.mav.command_long_send(...)`). With `tlog` set, every message sent and received is
    written with its 64-bit big-endian wall-clock microsecond stamp, the format pymavlink reads (a signed frame
    without its signature, as sim.mavlink.signing.without_signature keeps logs).
    """

    def __init__(self, url: str, tlog: BinaryIO | None = None, peer_system: int | None = None,
                 signing_key: bytes | None = None) -> None:
        self.url = LinkUrl.parse(url)
        # On udpin, replies go to whoever last sent a message from this system (any sender if None):
        # on 14550 every instance on the machine talks, and only one is ours.
        self._peer_system = peer_system
        self._tlog = tlog
        self._remote: tuple[str, int] | None = None
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if self.url.listen:
                self._socket.bind((self.url.host, self.url.port))
            else:
                self._remote = (self.url.host, self.url.port)
                self._socket.bind(("0.0.0.0", 0))
        except OSError as error:
            self._socket.close()
            raise UserError(f"cannot listen on {url}: {error.strerror}; is another ground station using it?") from None
        self._socket.setblocking(False)
        # At 20x a vehicle sends thousands of datagrams a second; a larger buffer rides out short pauses.
        self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        self.mav = mavlink.MAVLink(_DatagramSink(self), srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        if signing_key is not None:
            self.mav.signing.secret_key = signing_key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.timestamp = signing_timestamp(time.time())
        self._datagrams = DatagramParser()
        self.bad_datagrams = 0

    @property
    def has_peer(self) -> bool:
        return self._remote is not None

    def send_packet(self, packet: bytes) -> None:
        if self._remote is None:
            return  # on udpin nobody has spoken yet; the autopilot speaks first
        self._socket.sendto(packet, self._remote)
        self._log(packet)

    def send(self, message: mavlink.MAVLink_message) -> None:
        self.mav.send(message)

    def recv(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        """Wait up to `timeout_s` for datagrams; return the messages of all that are waiting."""
        readable, _, _ = select.select([self._socket], [], [], max(0.0, timeout_s))
        messages: list[mavlink.MAVLink_message] = []
        if not readable:
            return messages
        while True:
            try:
                datagram, sender = self._socket.recvfrom(_DATAGRAM_MAX_BYTES)
            except (BlockingIOError, InterruptedError):
                return messages
            except ConnectionRefusedError:
                continue  # an ICMP error for an earlier send; the next datagram is unaffected
            parsed = self._parse(datagram)
            if self.url.listen and any(self._peer_system in (None, m.get_srcSystem()) for m in parsed):
                self._remote = sender
            messages.extend(parsed)

    def _parse(self, datagram: bytes) -> list[mavlink.MAVLink_message]:
        good, bad = self._datagrams.parse(datagram)
        if bad or not good:
            self.bad_datagrams += 1
        for message in good:
            if self._peer_system in (None, message.get_srcSystem()):
                self._log(message.get_msgbuf())  # the vehicle's side of the conversation, not its neighbours'
        return good

    def _log(self, packet: bytes) -> None:
        if self._tlog is not None:
            self._tlog.write(struct.pack(">Q", int(time.time() * 1e6)) + without_signature(bytes(packet)))

    def close(self) -> None:
        self._socket.close()
        if self._tlog is not None:
            self._tlog.flush()
