"""ParamSetter: PARAM_SET until the vehicle's PARAM_VALUE echo, as MAVSDK's parameter client sets one (pure).

The vehicle answers a PARAM_SET with the parameter's value after the set: the value asked for when
it was taken, the old one when it was refused. The echo is recognised by its name; the set is
re-sent on silence and fails after `retries`.
"""


from gcs.link.exchange import Exchange, Message, Target
from sim.mavlink import MavParamType, mavlink

TIMEOUT_US = 500_000
RETRIES = 3
RELATIVE_TOLERANCE = 1e-6  # a REAL32 round trip


class ParamSetter(Exchange):
    """Sets the float parameter `name` to `value` on the target; `kept` is the value the vehicle reported."""

    def __init__(self, target: Target, name: str, value: float, timeout_us: int = TIMEOUT_US,
                 retries: int = RETRIES) -> None:
        super().__init__(target, timeout_us, retries)
        self.name, self.value = name, float(value)
        self.kept: float | None = None

    @property
    def answered(self) -> bool:
        """The vehicle echoed the parameter (with the value asked for, or the one it kept)."""
        return self.kept is not None

    def _opening(self) -> list[Message]:
        return [mavlink.MAVLink_param_set_message(self.target.sysid, self.target.compid, self.name.encode(), self.value,
                                                  MavParamType.REAL32)]

    _retry = _opening

    def _silence(self) -> str:
        return f"parameter {self.name}: no PARAM_VALUE after {self._timer.retries + 1} tries"

    def on_message(self, msg: Message, now_us: int) -> list[Message]:
        if self.done or not self._started or msg.get_type() != "PARAM_VALUE" or not self.target.is_reply(msg):
            return []
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
        if name.rstrip("\x00") != self.name:
            return []
        self.kept = float(msg.param_value)
        if abs(self.kept - self.value) > RELATIVE_TOLERANCE * max(1.0, abs(self.value)):
            self._fail(f"parameter {self.name}={self.value:g} refused; the vehicle kept {self.kept:g}")
        else:
            self._succeed()
        return []
