"""UDP MAVLink links: one non-blocking socket each, every datagram parsed on its own (sim.mavlink.datagram).

A link sends to its default remote and to every address that has talked to it, as PX4 SITL's
links answer their partner.
With a signing policy attached, every received message passes it before anything else sees it
(rejected ones are not logged either; SETUP_SIGNING is consumed by it, so its key never reaches
the .tlog), and every message sent is signed while a key is set. Unsigned frames are packed by
sim.mavlink.frame_pack (pymavlink's bytes, at a third of its cost).
"""

import functools
import ipaddress
import socket
from dataclasses import dataclass
from typing import Protocol

from autopilot.tlog import TlogWriter
from sim.errors import UserError
from sim.mavlink import MAVLinkMessage, mavlink
from sim.mavlink.datagram import DatagramParser
from sim.mavlink.frame_pack import pack_frame
from sim.mavlink.signing import FrameSigner, SigningClock

Address = tuple[str, int]

_MAX_PEERS = 8
_MAX_DATAGRAM_BYTES = 65535
_RECEIVE_BUFFER_BYTES = 1 << 21
"""Asked of the kernel (which caps it at net.core.rmem_max): a burst of a flood waits here instead of being dropped."""


@dataclass(frozen=True, slots=True)
class LinkStats:
    """Counters of one link since it opened."""

    datagrams_in: int
    messages_in: int
    bad_datagrams: int
    messages_out: int
    send_errors: int


@functools.lru_cache(maxsize=_MAX_PEERS)
def _is_loopback(host: str) -> bool:
    """Cached: parsing the address text costs more than decoding a frame, and a link hears few hosts."""
    return ipaddress.ip_address(host).is_loopback


class ReceivePolicy(Protocol):
    """What a link asks of the signing policy (autopilot.signing_gate.SigningGate)."""

    clock: SigningClock

    @property
    def key(self) -> bytes | None: ...

    def admit(self, msg: MAVLinkMessage, secure: bool, now_us: int) -> bool: ...


class UdpLink:
    """One MAVLink endpoint: bound UDP port, default remote, learned peers, optional .tlog."""

    def __init__(
        self,
        name: str,
        bind_port: int,
        remote: Address,
        source_system: int,
        source_component: int,
        tlog: TlogWriter | None = None,
        bind_host: str = "0.0.0.0",
        link_id: int = 0,
    ) -> None:
        self.name = name
        self.link_id = link_id  # recorded with each of its packets in the .tlog
        self.bind_port = bind_port
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((bind_host, bind_port))
        except OSError as exc:
            self._sock.close()
            raise UserError(
                f"UDP port {bind_port} for the {name} link is not available ({exc.strerror}): "
                "stop the process using it or choose another --instance"
            ) from None
        self._sock.setblocking(False)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RECEIVE_BUFFER_BYTES)
        self._encoder = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self._datagrams = DatagramParser()
        self._policy: ReceivePolicy | None = None
        self._signer: FrameSigner | None = None
        self._secure = False
        self._peers: list[Address] = [remote]
        self._tlog = tlog
        self._datagrams_in = 0
        self._messages_in = 0
        self._bad_datagrams = 0
        self._messages_out = 0
        self._send_errors = 0

    def attach_signing(self, policy: ReceivePolicy, link_id: int, secure: bool) -> None:
        """Admit received messages through `policy` and sign what is sent with its key, as link `link_id`.
        A `secure` link (the API link) counts as secure only for datagrams from this computer."""
        self._policy = policy
        self._signer = FrameSigner(self._encoder, link_id, policy.clock)
        self._secure = secure

    @property
    def socket(self) -> socket.socket:
        """The bound socket, for select() in the main loop."""
        return self._sock

    @property
    def peers(self) -> tuple[Address, ...]:
        return tuple(self._peers)

    def stats(self) -> LinkStats:
        return LinkStats(
            self._datagrams_in, self._messages_in, self._bad_datagrams, self._messages_out, self._send_errors
        )

    def poll(self, now_us: int, max_datagrams: int = 64) -> list[mavlink.MAVLink_message]:
        """Read what is waiting (never blocks). `now_us` stamps the .tlog records."""
        received: list[mavlink.MAVLink_message] = []
        for _ in range(max_datagrams):
            try:
                data, sender = self._sock.recvfrom(_MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # an ICMP error from an earlier send surfaces here; the socket stays usable
                continue
            self._datagrams_in += 1
            self._learn_peer(sender)
            messages, bad = self._datagrams.parse(data)
            self._bad_datagrams += bad
            if self._policy is not None and messages:
                secure = self._secure and _is_loopback(sender[0])
                messages = [msg for msg in messages if self._policy.admit(msg, secure, now_us)]
            self._messages_in += len(messages)
            if self._tlog is not None:
                for msg in messages:
                    self._tlog.write(msg.get_msgbuf(), now_us, self.link_id)
            received.extend(messages)
        return received

    def send(self, msg: mavlink.MAVLink_message, now_us: int, record: bool = True) -> None:
        """Pack `msg` with this link's sequence number and send it to every peer; `record` puts it in the .tlog."""
        if self._signer is not None and self._policy is not None:
            self._signer.key = self._policy.key
            packet = self._signer.pack(msg)
        else:
            packet = pack_frame(msg, self._encoder)
        self._encoder.seq = (self._encoder.seq + 1) % 256
        for peer in self._peers:
            try:
                self._sock.sendto(packet, peer)
            except OSError:
                self._send_errors += 1
        self._messages_out += 1
        if self._tlog is not None and record:
            self._tlog.write(packet, now_us, self.link_id)

    def close(self) -> None:
        self._sock.close()

    def _learn_peer(self, sender: Address) -> None:
        if sender in self._peers:
            return
        if len(self._peers) >= _MAX_PEERS:
            del self._peers[1]  # keep the default remote, forget the oldest learned peer
        self._peers.append(sender)
