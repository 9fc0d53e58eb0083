"""The MAVLink vocabulary (sim/mavlink): its values match the dialect, and nothing else spells MAVLink numbers."""

import ast
import math
import pathlib
import re

import pytest
from pymavlink.dialects.v20 import common as dialect

from sim import mavlink as vocabulary
from sim.mavlink import FlightMode, MavFrame, MavMissionResult, MissionItem, decode_custom_mode, px4_ports
from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.unit

CHECKED_PACKAGES = ("autopilot", "sim", "gcs")
"""Packages that must spell every MAVLink value through the vocabulary."""
VOCABULARY = PROJECT_ROOT / "sim" / "mavlink"

_DIALECT_PREFIX = {
    "MavResult": "MAV_RESULT_", "MavMissionResult": "MAV_MISSION_", "MavMissionType": "MAV_MISSION_TYPE_",
    "MavFrame": "MAV_FRAME_", "MavCmd": "MAV_CMD_", "MavSeverity": "MAV_SEVERITY_", "MavType": "MAV_TYPE_",
    "MavAutopilot": "MAV_AUTOPILOT_", "MavState": "MAV_STATE_", "MavModeFlag": "MAV_MODE_FLAG_",
    "MavLandedState": "MAV_LANDED_STATE_", "MavParamType": "MAV_PARAM_TYPE_", "MissionState": "MISSION_STATE_",
    "MavSysStatusSensor": "MAV_SYS_STATUS_", "MavProtocolCapability": "MAV_PROTOCOL_CAPABILITY_",
    "MavBatteryChargeState": "MAV_BATTERY_CHARGE_STATE_", "MavBatteryFunction": "MAV_BATTERY_FUNCTION_",
    "MavBatteryType": "MAV_BATTERY_TYPE_", "FailureUnit": "FAILURE_UNIT_", "FailureType": "FAILURE_TYPE_",
    "MavVtolState": "MAV_VTOL_STATE_", "MavComponent": "MAV_COMP_ID_", "GpsFixType": "GPS_FIX_TYPE_",
    "PositionTargetTypemask": "POSITION_TARGET_TYPEMASK_", "MavParamError": "MAV_PARAM_ERROR_",
}
_DIALECT_SPELLING = {("GpsFixType", "FIX_3D"): "GPS_FIX_TYPE_3D_FIX", ("GpsFixType", "NO_FIX"): "GPS_FIX_TYPE_NO_FIX"}
# Newer than the pymavlink release treehop pins.
_NOT_IN_DIALECT = {("MavResult", "COMMAND_UNSUPPORTED_MAV_FRAME")}

# Fields whose integer values are MAVLink enums: comparing them or passing them a bare number is a literal.
_ENUM_FIELDS = frozenset({
    "frame", "command", "result", "type", "autopilot", "base_mode", "custom_mode", "system_status", "mission_type",
    "severity", "landed_state", "mission_state", "mission_mode", "param_type", "coordinate_frame", "type_mask",
    "opcode", "req_opcode",
})
_DIALECT_CONSTANT = re.compile(r"^(MAV_|GPS_FIX_TYPE_|MISSION_STATE_|POSITION_TARGET_TYPEMASK_)")
_MAVLINK_WORD = re.compile(
    r"(^|_)(MAV|FRAME|RESULT|SEVERITY|MISSION_TYPE|MISSION_STATE|MISSION_MODE|CMD|ACCEPTED|DENIED|UNSUPPORTED"
    r"|REJECTED|IGNORE|FTP|PARAM_ERROR|TYPEMASK|COMPID|MSG_ID)(_|$)")


@pytest.mark.parametrize("enum_name", sorted(_DIALECT_PREFIX))
def test_every_value_is_the_dialects(enum_name: str) -> None:
    for member in getattr(vocabulary, enum_name):
        if (enum_name, member.name) in _NOT_IN_DIALECT:
            continue
        spelling = _DIALECT_SPELLING.get((enum_name, member.name), _DIALECT_PREFIX[enum_name] + member.name)
        assert getattr(dialect, spelling) == member.value, spelling


def test_px4_custom_mode_round_trip() -> None:
    for mode in FlightMode:
        assert FlightMode.from_custom_mode(mode.custom_mode) is mode
    assert decode_custom_mode(FlightMode.MISSION.custom_mode) == (4, 4)
    assert FlightMode.MISSION.custom_mode == 0x04040000  # what QGC shows for AUTO.MISSION
    assert FlightMode.from_px4(4, 0) is None  # AUTO needs a sub mode
    assert FlightMode.from_px4(3, 2) is FlightMode.POSCTL  # POSCTL's own sub modes


def test_px4_port_scheme() -> None:
    ports = px4_ports(3)
    assert (ports.gcs_bind, ports.gcs_remote, ports.api_bind, ports.api_remote) == (18573, 14550, 14583, 14543)


def test_mission_item_wire_round_trip() -> None:
    item = MissionItem(4, MavFrame.GLOBAL_RELATIVE_ALT_INT, 16, 0, 1, 0.0, 0.25, 0.0, math.nan,
                       473977420, 85455940, 2.5)
    msg = item.to_message(1, 1)
    decoded = dialect.MAVLink(None).decode(bytearray(msg.pack(dialect.MAVLink(None, 255, 190))))
    assert MissionItem.from_message(decoded).wire_fields() == item.wire_fields()
    legacy = dialect.MAVLink(None).decode(bytearray(item.to_legacy_message(1, 1).pack(dialect.MAVLink(None, 255, 190))))
    back, result = MissionItem.from_legacy_message(legacy)
    assert result is MavMissionResult.ACCEPTED and back is not None and abs(back.x - item.x) <= 50  # float32 degrees


def test_legacy_item_out_of_range_names_the_coordinate() -> None:
    msg = dialect.MAVLink_mission_item_message(1, 1, 0, MavFrame.GLOBAL, 16, 0, 1, 0, 0, 0, 0, 47.0, math.nan, 5.0, 0)
    assert MissionItem.from_legacy_message(msg) == (None, MavMissionResult.INVALID_PARAM6_Y)


def mavlink_literals(path: pathlib.Path) -> list[str]:
    """Where `path` spells a MAVLink value as a number or through the dialect instead of the vocabulary."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: list[str] = []

    def where(node: ast.AST, what: str) -> None:
        found.append(f"{path.name}:{getattr(node, 'lineno', 0)}: {what}")

    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _DIALECT_CONSTANT.match(node.attr):
            where(node, f"dialect constant {node.attr}")
        elif isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(_is_enum_field(s) for s in sides) and any(_is_int_literal(s) for s in sides):
                where(node, "enum field compared with a number")
        elif isinstance(node, ast.keyword) and node.arg in _ENUM_FIELDS and _is_int_literal(node.value):
            where(node, f"{node.arg}= a number")
        elif isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None and _is_int_literal(node.value):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                for name in _names(target):
                    if _MAVLINK_WORD.search(name):
                        where(node, f"{name} = a number")
    return found


def _is_enum_field(node: ast.AST) -> bool:
    return isinstance(node, ast.Attribute) and node.attr in _ENUM_FIELDS


def _is_int_literal(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return type(node.value) is int
    if isinstance(node, ast.UnaryOp):
        return _is_int_literal(node.operand)
    if isinstance(node, (ast.Tuple, ast.Set, ast.List)):
        return bool(node.elts) and all(_is_int_literal(e) for e in node.elts)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "frozenset":
        return len(node.args) == 1 and _is_int_literal(node.args[0])
    return False


def _names(target: ast.AST) -> list[str]:
    if isinstance(target, ast.Name):
        return [target.id]
    if isinstance(target, ast.Tuple):
        return [n for e in target.elts for n in _names(e)]
    return []


@pytest.mark.parametrize("package", CHECKED_PACKAGES)
def test_no_mavlink_literal_outside_the_vocabulary(package: str) -> None:
    found = [hit for path in sorted((PROJECT_ROOT / package).rglob("*.py")) if VOCABULARY not in path.parents
             for hit in mavlink_literals(path)]
    assert not found, found


def test_the_literal_finder_sees_each_spelling(tmp_path: pathlib.Path) -> None:
    module = tmp_path / "bad.py"
    module.write_text(
        "FRAME_LOCAL_NED = 1\n"
        "MAV_RESULT_DENIED, MAV_RESULT_FAILED = 2, 4\n"
        "ok = msg.frame == 6\n"
        "ok = item.command in (16, 22)\n"
        "ack(result=0)\n"
        "x = mavlink.MAV_CMD_NAV_LAND\n"
        "fine = msg.seq == 3\n"
    )
    lines = sorted({int(hit.split(":")[1]) for hit in mavlink_literals(module)})
    assert lines == [1, 2, 3, 4, 5, 6]
