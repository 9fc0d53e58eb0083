"""The autopilot's signing policy (pure): which received frames get through, and SETUP_SIGNING.

MAV_SIGN_CFG says where signing is required, as PX4's parameter of that name: 0 nowhere (a key,
when set, still signs every frame sent and authenticates signed ones received), 1 (default) on
every link except the secure one once a key is set, 2 on every link, and then without a key
nothing but the allowlist (and SETUP_SIGNING on the secure link, to provision one) passes: it
fails closed, the fix of PX4#26813. The secure link is the
API link heard from loopback: PX4's "USB", where MAVSDK and onboard scripts connect.

Where signing is required, an unsigned or MAVLink 1 frame passes only when its message is on
PX4's unsigned allowlist (HEARTBEAT, RADIO_STATUS, ADSB_VEHICLE, COLLISION), and it is not
authenticated: an unsigned HEARTBEAT does not feed the data-link timer while a key is set (see
autopilot/sender_check.py). A signed frame that fails verification (wrong key, replay, a new
stream over a minute old, a changed link id) is always dropped. Every dropped frame is counted by
its reason (`SigningCounters.rejected_by`); the exit line and the .rrd (autopilot/signing) show them.

SETUP_SIGNING is taken when disarmed and either signed with the current key or heard on the
secure link; an all-zero key turns signing off only when the request is signed. It is consumed
here (never forwarded to the vehicle, never in the .tlog) and its outcome is an Event.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum, IntEnum

from autopilot.types import Event, ParamReader
from sim.mavlink import MAVLinkMessage, MavSeverity, mavlink
from sim.mavlink.signing import DISABLED_KEY, SigningClock, StreamVerifier, Verdict, signed_frame

UNSIGNED_ALLOWLIST = frozenset((
    mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_ADSB_VEHICLE,
    mavlink.MAVLINK_MSG_ID_COLLISION,
))


class SignCfg(IntEnum):
    """MAV_SIGN_CFG."""

    OPTIONAL = 0
    EXCEPT_SECURE_LINK = 1
    ALWAYS = 2


class Rejection(Enum):
    """Why the policy dropped a frame."""

    UNSIGNED = "unsigned"
    MAVLINK1 = "MAVLink 1"
    NO_KEY = "no key to verify"
    BAD_SIGNATURE = "bad signature"  # a wrong key, or a valid frame with its link id changed
    REPLAYED = "replayed"
    STALE_STREAM = "stale stream"


_REJECTION_OF = {Verdict.BAD_SIGNATURE: Rejection.BAD_SIGNATURE, Verdict.REPLAYED: Rejection.REPLAYED,
                 Verdict.STALE_STREAM: Rejection.STALE_STREAM}
_SIGNED_BADLY = (Rejection.BAD_SIGNATURE, Rejection.REPLAYED, Rejection.STALE_STREAM)


@dataclass(slots=True)
class SigningCounters:
    """Frames seen by the policy since start."""

    authenticated: int = 0
    unsigned_allowed: int = 0
    rejected_by: dict[Rejection, int] = field(default_factory=lambda: dict.fromkeys(Rejection, 0))

    @property
    def badsig(self) -> int:
        """Signed frames that failed verification (pymavlink's badsig_count)."""
        return sum(self.rejected_by[reason] for reason in _SIGNED_BADLY)

    @property
    def rejected(self) -> int:
        return sum(self.rejected_by.values())

    def summary(self) -> str:
        reasons = ", ".join(f"{reason.value} {count}" for reason, count in self.rejected_by.items())
        return (f"{self.authenticated} authenticated, {self.unsigned_allowed} unsigned allowed, {self.badsig} badsig, "
                f"{self.rejected} rejected ({reasons})")


class SigningGate:
    """Admits received frames; keeps the key, the clock and the stream timestamps.

    `on_key_change(key)` is told of every key SETUP_SIGNING installs (None: signing turned off),
    so the process can store it; `armed()` says whether the vehicle is armed.
    """

    def __init__(self, params: ParamReader, clock: SigningClock, key: bytes | None, system_id: int,
                 armed: Callable[[], bool], on_key_change: Callable[[bytes | None], None]) -> None:
        self._params = params
        self.clock = clock
        self._system_id = system_id
        self._armed = armed
        self._on_key_change = on_key_change
        self.counters = SigningCounters()
        self.events: list[Event] = []
        self._verifier: StreamVerifier | None = None
        self._set_key(key)

    @property
    def key(self) -> bytes | None:
        return self._key

    @property
    def active(self) -> bool:
        """A key is set: outgoing frames are signed and only signed heartbeats count."""
        return self._key is not None

    def required(self, secure: bool) -> bool:
        cfg = int(self._params.get("MAV_SIGN_CFG"))
        if cfg == SignCfg.ALWAYS:
            return True
        return cfg == SignCfg.EXCEPT_SECURE_LINK and self.active and not secure

    def admit(self, msg: MAVLinkMessage, secure: bool, now_us: int) -> bool:
        """Whether `msg` (as received, on a link that is `secure` or not) reaches the vehicle."""
        frame = bytes(msg.get_msgbuf())
        authenticated = False
        signed = signed_frame(frame) is not None
        if signed and self._verifier is not None:
            verdict = self._verifier.verify(frame)
            if verdict is not Verdict.ACCEPTED:
                return self._reject(_REJECTION_OF[verdict])
            authenticated = True
            self.counters.authenticated += 1
        elif self.required(secure):
            provisioning = secure and msg.get_msgId() == mavlink.MAVLINK_MSG_ID_SETUP_SIGNING
            if msg.get_msgId() not in UNSIGNED_ALLOWLIST and not provisioning:
                return self._reject(_unverifiable(frame, signed))
            self.counters.unsigned_allowed += 1
        msg._signed = authenticated  # what pymavlink's get_signed() reports: verified with our key
        if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_SETUP_SIGNING:
            self._setup_signing(msg, secure, now_us)
            return False
        return True

    def _reject(self, reason: Rejection) -> bool:
        self.counters.rejected_by[reason] += 1
        return False

    def _setup_signing(self, msg: MAVLinkMessage, secure: bool, now_us: int) -> None:
        if msg.target_system != self._system_id:
            return
        new_key = bytes(msg.secret_key)
        signed = msg.get_signed()
        refusal: str | None
        if self._armed():
            refusal = "SETUP_SIGNING refused while armed"  # texts fit one STATUSTEXT
        elif new_key == DISABLED_KEY:
            refusal = None if signed else "disabling needs the current key"
        elif not (signed or secure):
            refusal = "SETUP_SIGNING needs the API link or the key"
        else:
            refusal = None
        if refusal is not None:
            self.events.append(Event(now_us, MavSeverity.WARNING, f"Signing: {refusal}"))
            return
        key = None if new_key == DISABLED_KEY else new_key
        self.clock.observe(msg.initial_timestamp)
        self._set_key(key)
        self._on_key_change(key)
        text = "Signing: new key set" if key else "Signing: disabled"
        self.events.append(Event(now_us, MavSeverity.NOTICE, text))

    def _set_key(self, key: bytes | None) -> None:
        self._key = key
        self._verifier = None if key is None else StreamVerifier(key, self.clock)

    def drain_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events


def _unverifiable(frame: bytes, signed: bool) -> Rejection:
    """Why a frame the policy cannot verify was dropped where signing is required."""
    if signed:
        return Rejection.NO_KEY
    return Rejection.MAVLINK1 if frame[0] == mavlink.PROTOCOL_MARKER_V1 else Rejection.UNSIGNED
