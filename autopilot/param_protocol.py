"""The MAVLink parameter protocol over a ParamStore, as PX4 answers it (pure).

PARAM_REQUEST_LIST streams every parameter with a stable param_count and param_index, a few per
tick; PARAM_REQUEST_READ looks up by index when param_index >= 0, else by name; PARAM_SET is
always echoed with PARAM_VALUE, carrying the old value when the store refused the new one
(the refusal is also explained in a STATUSTEXT). INT32 values travel bytewise in the float
field (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE). Unknown names get PARAM_ERROR.
"""

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.params import ParamError, ParamStore, ParamType
from sim.mavlink import FtpError, FtpOpcode, MavParamError, MavParamType, mavlink

_INT_TYPES = (MavParamType.INT32, MavParamType.UINT32, MavParamType.INT16,
              MavParamType.UINT16, MavParamType.INT8, MavParamType.UINT8)
_LIST_BATCH = 10


def int_to_wire(value: int) -> float:
    """An INT32 value's bits reinterpreted as the float that carries it on the wire."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def wire_to_int(value: float) -> int:
    """The INT32 whose bits a PARAM_SET/PARAM_VALUE float field carries."""
    return struct.unpack("<i", struct.pack("<f", value))[0]


@dataclass(frozen=True, slots=True)
class Refusal:
    """A PARAM_SET the store refused: the name and the store's reason."""

    name: str
    reason: str


class ParamProtocol:
    """Answers the parameter messages of one component (our system id, component 1)."""

    def __init__(self, store: ParamStore, own_system: int, own_component: int = 1,
                 on_refusal: Callable[[Refusal], None] | None = None) -> None:
        self._store = store
        self._own_system = own_system
        self._own_component = own_component
        self._on_refusal = on_refusal
        self._list_next: int | None = None
        self.refused_sets = 0

    @property
    def streaming(self) -> bool:
        return self._list_next is not None

    def on_message(self, msg: mavlink.MAVLink_message) -> list[mavlink.MAVLink_message]:
        """Replies to one PARAM_* message (an empty list when it is not for us or starts a list)."""
        if msg.target_system != self._own_system or msg.target_component not in (self._own_component, 0):
            return []
        msg_id = msg.get_msgId()
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
            self._list_next = 0
            return []
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ:
            return self._read(msg)
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_SET:
            return self._set(msg)
        return []

    def tick(self) -> list[mavlink.MAVLink_message]:
        """The next few PARAM_VALUEs of a running list download."""
        if self._list_next is None:
            return []
        end = min(self._store.count, self._list_next + _LIST_BATCH)
        out = [self.value_message(index) for index in range(self._list_next, end)]
        self._list_next = None if end >= self._store.count else end
        return out

    def value_message(self, index: int) -> mavlink.MAVLink_param_value_message:
        spec = self._store.spec_at(index)
        value = self._store.get(spec.name)
        if spec.type is ParamType.INT32:
            wire, wire_type = int_to_wire(int(value)), MavParamType.INT32
        else:
            wire, wire_type = float(value), MavParamType.REAL32
        return mavlink.MAVLink_param_value_message(spec.name.encode(), wire, wire_type, self._store.count, index)

    def _read(self, msg: mavlink.MAVLink_message) -> list[mavlink.MAVLink_message]:
        if msg.param_index >= 0:
            if msg.param_index >= self._store.count:
                return [self._error(msg, msg.param_id, msg.param_index, MavParamError.DOES_NOT_EXIST)]
            return [self.value_message(msg.param_index)]
        name = _name(msg.param_id)
        if name not in self._store:
            return [self._error(msg, name, -1, MavParamError.DOES_NOT_EXIST)]
        return [self.value_message(self._store.index_of(name))]

    def _set(self, msg: mavlink.MAVLink_message) -> list[mavlink.MAVLink_message]:
        name = _name(msg.param_id)
        if name not in self._store:
            self._refuse(Refusal(name, f"unknown parameter {name}"))
            return [self._error(msg, name, -1, MavParamError.DOES_NOT_EXIST)]
        value = wire_to_int(msg.param_value) if msg.param_type in _INT_TYPES else msg.param_value
        try:
            if isinstance(value, float) and not math.isfinite(value):
                raise ParamError(f"{name}: {value} is not a finite number")
            self._store.set(name, value)
        except ParamError as exc:
            self._refuse(Refusal(name, str(exc)))
        return [self.value_message(self._store.index_of(name))]

    def _refuse(self, refusal: Refusal) -> None:
        self.refused_sets += 1
        if self._on_refusal is not None:
            self._on_refusal(refusal)

    def _error(self, msg: mavlink.MAVLink_message, name: str, index: int, error: int) -> mavlink.MAVLink_message:
        return mavlink.MAVLink_param_error_message(
            msg.get_srcSystem(), msg.get_srcComponent(), _name(name).encode(), index, error
        )


def _name(param_id: str | bytes) -> str:
    """param_id as text: char[16], NUL-padded and not terminated when full."""
    if isinstance(param_id, bytes):
        param_id = param_id.decode("ascii", errors="replace")
    return param_id.split("\x00", 1)[0][:16]


# MAVLink FTP: treehop has no file server. MAVProxy (and QGC) first try to fetch the parameters as
# @PARAM/param.pck over FTP and fall back to PARAM_REQUEST_LIST after ~11 s of silence; a NAK
# makes them fall back at once.
_FTP_HEADER = struct.Struct("<HBBBBBBI")
_NAK_PAYLOAD_SIZE = 251


def ftp_nak(msg: mavlink.MAVLink_message, own_system: int) -> mavlink.MAVLink_message | None:
    """The NAK for a FILE_TRANSFER_PROTOCOL request addressed to us (None otherwise)."""
    if msg.target_system not in (own_system, 0) or len(msg.payload) < _FTP_HEADER.size:
        return None
    seq, session, opcode, *_ = _FTP_HEADER.unpack_from(bytes(msg.payload))
    error = FtpError.FILE_NOT_FOUND if opcode == FtpOpcode.OPEN_FILE_RO else FtpError.UNKNOWN_COMMAND
    header = _FTP_HEADER.pack((seq + 1) & 0xFFFF, session, FtpOpcode.NAK, 1, opcode, 0, 0, 0)
    payload = (header + bytes([error])).ljust(_NAK_PAYLOAD_SIZE, b"\x00")
    return mavlink.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(), list(payload))
