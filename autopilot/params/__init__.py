"""The parameter system: specs, the running store, the per-owner tables and QGC .params files.

    from autopilot.params import ParamStore, ParamError
    store = ParamStore.default()
    store.set("MPC_XY_P", 0.9)        # ParamError with the reason if refused; the value is then unchanged
"""

from autopilot.params.qgc_params_file import (
    ParamsFileLoad,
    apply_params_text,
    format_params,
    load_params_file,
    save_params_file,
)
from autopilot.params.spec import MAX_NAME_LENGTH, ParamError, ParamSpec, ParamType, float_param, int_param
from autopilot.params.store import ParamStore, default_table

PARAMS = default_table()
"""Every table's specs in store order (a snapshot taken at import)."""

__all__ = [
    "MAX_NAME_LENGTH",
    "PARAMS",
    "ParamError",
    "ParamSpec",
    "ParamStore",
    "ParamType",
    "ParamsFileLoad",
    "apply_params_text",
    "default_table",
    "float_param",
    "format_params",
    "int_param",
    "load_params_file",
    "save_params_file",
]
