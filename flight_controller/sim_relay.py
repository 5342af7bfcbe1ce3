"""The SITL's SIM_* parameters in the vehicle's own parameter list, where ArduPilot users look
for them (MAVProxy's `param show SIM_WIND_SPD`, QGroundControl's parameter page).

The names are the protocol layer's (mavlink_io.identity.SIM_PARAMETERS): they follow the flight
controller's own in its list from the start, so the count stations see never changes. The
values come from the SITL: the flight controller asks for its table over the HIL link
(PARAM_REQUEST_LIST to component 51, again every second until every value has come); until
then a value reads as NaN (unknown), and when it comes every station is told. A station's
PARAM_SET of one is passed on, and the SITL's PARAM_VALUE echo (the new value, or the old one
if it refused) is the station's answer. A change made elsewhere (the scripted station sets the
wind on the SITL's truth port) reaches the flight controller as an unasked PARAM_VALUE and is
announced to every station. The table is the SITL's: the flight controller never saves it.
"""

from __future__ import annotations

import math
import time

from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.identity import SIM_PARAMETERS, SITL_COMPONENT_ID

REQUEST_EVERY_S = 1.0


class SimRelay:
    def __init__(self, hil: MavlinkEndpoint):
        self.hil = hil
        self.names = list(SIM_PARAMETERS)
        self.values: dict[str, float] = {name: math.nan for name in self.names}
        self._next_request = 0.0
        self.waiting: dict[str, list] = {}  # name -> stations waiting, in the order they asked

    @property
    def complete(self) -> bool:
        return all(math.isfinite(v) for v in self.values.values())

    def service(self) -> None:
        """Asks for the table until every value has come (the SITL may start after us)."""
        now = time.monotonic()
        if self.complete or now < self._next_request:
            return
        self._next_request = now + REQUEST_EVERY_S
        self.hil.send(self.hil.mav.param_request_list_encode(0, SITL_COMPONENT_ID))

    def answered(self, name: str):
        """The station the SITL's latest echo of `name` answers, or None (nobody asked)."""
        queue = self.waiting.get(name)
        return queue.pop(0) if queue else None

    def on_value(self, msg) -> tuple[str, bool]:
        """A PARAM_VALUE from the SITL: (its name, whether the value is news: changed, or
        known for the first time)."""
        name = mavlink_text(msg.param_id)
        value = float(msg.param_value)
        if name not in self.values or not math.isfinite(value):
            return name, False  # not one of ours (a newer SITL's): left out
        changed = self.values[name] != value
        self.values[name] = value
        return name, changed

    def set(self, name: str, value: float, station) -> None:
        """Passes a station's PARAM_SET on; the SITL's echo (they come in order) answers it."""
        self.waiting.setdefault(name, []).append(station)
        self.hil.send(self.hil.mav.param_set_encode(0, SITL_COMPONENT_ID, name.encode(),
                                                    float(value),
                                                    mavlink.MAV_PARAM_TYPE_REAL32))
