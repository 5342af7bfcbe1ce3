"""The MAVLink parameter protocol, served once for every parameter table on a link.

A table is anything with `names` (the parameters in index order), `get(name) -> float` and
`set(name, value) -> bool` (False: refused, the value is unchanged). The server answers
PARAM_REQUEST_LIST with every PARAM_VALUE, PARAM_REQUEST_READ by name or (with an empty name)
by index, and PARAM_SET with the value now in force, whether the set was applied or refused, as
the protocol asks. A PARAM_SET of an unknown name is not answered. All values are REAL32.
Messages addressed to another system (with system_id given) or component are left alone.
"""

from __future__ import annotations

import math
from typing import Protocol

from .endpoint import MavlinkEndpoint, mavlink, mavlink_text

PARAMETER_MESSAGES = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")


class ParameterTable(Protocol):
    @property
    def names(self) -> list[str]: ...

    def get(self, name: str) -> float: ...

    def set(self, name: str, value: float) -> bool: ...


class ParameterServer:
    """Serves `table` on `endpoint` for messages addressed to `component_id` (or to every
    component, 0) of `system_id` (or to every system, 0); None takes any."""

    def __init__(self, endpoint: MavlinkEndpoint, table: ParameterTable,
                 component_id: int | None = None, system_id: int | None = None):
        self.endpoint, self.table, self.component_id = endpoint, table, component_id
        self.system_id = system_id
        self.refused_sets = 0  # unknown names, non-finite or refused values

    def handle(self, msg, address) -> str | None:
        """Answers one message if it is a parameter message for us; returns the name of a
        parameter that a PARAM_SET changed, else None."""
        kind = msg.get_type()
        if kind not in PARAMETER_MESSAGES or not self._for_us(msg):
            return None
        names = list(self.table.names)
        if kind == "PARAM_REQUEST_LIST":
            for index, name in enumerate(names):
                self._value(name, index, names, address)
            return None
        name = mavlink_text(msg.param_id)
        if kind == "PARAM_REQUEST_READ":
            if not name and 0 <= msg.param_index < len(names):
                name = names[msg.param_index]
            if name in names:
                self._value(name, names.index(name), names, address)
            return None
        if name not in names:
            self.refused_sets += 1
            return None
        value = float(msg.param_value)
        applied = math.isfinite(value) and self.table.set(name, value)
        if not applied:
            self.refused_sets += 1
        self._value(name, names.index(name), names, address)
        return name if applied else None

    def send_value(self, name: str, address) -> None:
        """PARAM_VALUE of one parameter (e.g. a change, to the other stations)."""
        names = list(self.table.names)
        self._value(name, names.index(name), names, address)

    def _for_us(self, msg) -> bool:
        if self.system_id is not None and msg.target_system not in (0, self.system_id):
            return False
        return self.component_id is None or msg.target_component in (0, self.component_id)

    def _value(self, name: str, index: int, names: list[str], address) -> None:
        self.endpoint.send(self.endpoint.mav.param_value_encode(
            name.encode(), float(self.table.get(name)), mavlink.MAV_PARAM_TYPE_REAL32,
            len(names), index), address)
