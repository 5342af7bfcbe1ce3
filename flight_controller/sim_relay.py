"""The SITL's SIM_* parameters in the vehicle's own parameter list, where ArduPilot users look
for them (MAVProxy's `param show SIM_WIND_SPD`, QGroundControl's parameter page).

The flight controller asks the SITL for its table over the HIL link (PARAM_REQUEST_LIST to
component 51, again every second until every index has come) and keeps the values; once the
table is complete its names follow the flight controller's own in the list. A station's
PARAM_SET of one is passed on, and the SITL's PARAM_VALUE echo (the new value, or the old one
if it refused) is the station's answer. A change made elsewhere (the scripted station sets the
wind on the SITL's truth port) reaches the flight controller as an unasked PARAM_VALUE and is
announced to every station. The table is the SITL's: the flight controller never saves it.
"""

from __future__ import annotations

import time

from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.identity import SITL_COMPONENT_ID

REQUEST_EVERY_S = 1.0


class SimRelay:
    def __init__(self, hil: MavlinkEndpoint):
        self.hil = hil
        self.values: dict[str, float] = {}
        self._by_index: dict[int, str] = {}
        self._count: int | None = None
        self._next_request = 0.0
        self.waiting: dict[str, list] = {}  # name -> stations waiting, in the order they asked

    @property
    def names(self) -> list[str]:
        """The SITL's parameters in its own order, once every one has come (else none)."""
        if self._count is None or len(self._by_index) < self._count:
            return []
        return [self._by_index[i] for i in range(self._count)]

    def service(self) -> None:
        """Asks for the table until it is complete (the SITL may start after us)."""
        now = time.monotonic()
        if self.names or now < self._next_request:
            return
        self._next_request = now + REQUEST_EVERY_S
        self.hil.send(self.hil.mav.param_request_list_encode(0, SITL_COMPONENT_ID))

    def answered(self, name: str):
        """The station the SITL's latest echo of `name` answers, or None (nobody asked)."""
        queue = self.waiting.get(name)
        return queue.pop(0) if queue else None

    def on_value(self, msg) -> tuple[str, bool]:
        """A PARAM_VALUE from the SITL: (its name, whether the value changed)."""
        name = mavlink_text(msg.param_id)
        value = float(msg.param_value)
        if 0 <= msg.param_index < msg.param_count <= 1000:
            self._count = msg.param_count
            self._by_index[msg.param_index] = name
        changed = name in self.values and self.values[name] != value
        self.values[name] = value
        return name, changed

    def set(self, name: str, value: float, station) -> None:
        """Passes a station's PARAM_SET on; the SITL's echo (they come in order) answers it."""
        self.waiting.setdefault(name, []).append(station)
        self.hil.send(self.hil.mav.param_set_encode(0, SITL_COMPONENT_ID, name.encode(),
                                                    float(value),
                                                    mavlink.MAV_PARAM_TYPE_REAL32))
