"""The SITL's own MAVLink stream: ground truth out, SIM_* parameters in.

Out, to the logger / scenario runner (and to whoever has talked to this port): HEARTBEAT 1 Hz;
ATTITUDE and LOCAL_POSITION_NED in MAVLink's convention (MODEL.md §8); GLOBAL_POSITION_INT;
NAMED_VALUE_FLOAT for rotor speeds, thrusts, torques, mu, powers, brakes and tether tension.
In: the parameter protocol for the environment, so a scenario or a person can change it mid-run:
    SIM_WIND_SPD  wind speed, m/s (0..60)
    SIM_WIND_DIR  direction the wind comes FROM, deg clockwise from north (meteorological;
                  0 = from the north, which is the model's wind along +X since north = -X)
Out-of-range, non-finite or unknown PARAM_SETs are answered with the unchanged value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import conventions
from .link import MavlinkEndpoint, mavlink, mavlink_text
from .truth import Truth

SIM_PARAMS = {"SIM_WIND_SPD": (0.0, 60.0), "SIM_WIND_DIR": (-360.0, 360.0)}


@dataclass(frozen=True)
class StreamRates:
    attitude_hz: float = 50.0
    position_hz: float = 10.0
    values_hz: float = 5.0
    heartbeat_hz: float = 1.0


def wind_from_direction_deg(model_direction_deg: float) -> float:
    """SIM_WIND_DIR (from, clockwise from north) of the model's toward-angle from +X to +Y."""
    return (-model_direction_deg) % 360.0


def model_direction_deg(wind_from_deg: float) -> float:
    return -wind_from_deg


class TruthStream:
    """Publishes truth at its rates; answers the parameter protocol for SIM_* parameters."""

    def __init__(self, endpoint: MavlinkEndpoint, wind_speed: float, wind_direction_deg: float,
                 rates: StreamRates = StreamRates(), home=(28.6024, -81.2001, 30.0)):
        self.endpoint = endpoint
        self.rates = rates
        self.home = home
        self.values = {"SIM_WIND_SPD": wind_speed,
                       "SIM_WIND_DIR": wind_from_direction_deg(wind_direction_deg)}
        self.listeners: set = set()
        self._next = {"attitude": 0.0, "position": 0.0, "values": 0.0, "heartbeat": 0.0}
        self.rejected_param_sets = 0

    @property
    def wind(self) -> tuple[float, float]:
        """(speed m/s, model direction deg) as the parameters now say."""
        return self.values["SIM_WIND_SPD"], model_direction_deg(self.values["SIM_WIND_DIR"])

    def send(self, msg) -> None:
        """Sends one message (e.g. a STATUSTEXT) to every listener now."""
        self._send_bytes(msg.pack(self.endpoint.mav))

    def _send_bytes(self, buf: bytes) -> None:
        targets = set(self.listeners)
        if self.endpoint.remote:
            targets.add(self.endpoint.remote)
        for address in targets:
            self.endpoint.send_bytes(buf, address)

    def _due(self, what: str, t: float, rate: float) -> bool:
        if t + 1e-9 < self._next[what]:
            return False
        self._next[what] = t + 1.0 / rate
        return True

    def publish(self, truth: Truth) -> None:
        """Sends what is due at truth.t_s, in one datagram."""
        due = self._due_messages(truth)
        if due:
            self._send_bytes(b"".join(msg.pack(self.endpoint.mav) for msg in due))

    def _due_messages(self, truth: Truth) -> list:
        t = truth.t_s
        due = []
        boot_ms = int(round(t * 1000.0)) & 0xFFFFFFFF
        mav = self.endpoint.mav
        if self._due("heartbeat", t, self.rates.heartbeat_hz):
            due.append(mav.heartbeat_encode(mavlink.MAV_TYPE_GENERIC, mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, mavlink.MAV_STATE_ACTIVE))
        if self._due("attitude", t, self.rates.attitude_hz):
            roll, pitch, yaw = conventions.euler_from_model(*truth.attitude_rad)
            p, q, r = conventions.to_frd(truth.omega_body_rad_s)
            due.append(mav.attitude_encode(boot_ms, roll, pitch, yaw, p, q, r))
        if self._due("position", t, self.rates.position_hz):
            n, e, d = conventions.to_ned(truth.position_m)
            vn, ve, vd = conventions.to_ned(truth.velocity_m_s)
            due.append(mav.local_position_ned_encode(boot_ms, n, e, d, vn, ve, vd))
            lat, lon, alt = conventions.geodetic_from_ned(n, e, d, *self.home)
            yaw = conventions.euler_from_model(*truth.attitude_rad)[2]
            due.append(mav.global_position_int_encode(
                boot_ms, int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
                int(round(-d * 1000)), int(round(vn * 100)), int(round(ve * 100)),
                int(round(vd * 100)), int(round(math.degrees(yaw) % 360 * 100))))
        if self._due("values", t, self.rates.values_hz):
            for name, value in truth.named_values().items():
                due.append(mav.named_value_float_encode(boot_ms, name.encode(), float(value)))
        return due

    def handle(self, messages) -> dict:
        """Answers parameter messages; returns the SIM_* values that changed."""
        changed = {}
        for msg, address, _ in messages:
            self.listeners.add(address)
            kind = msg.get_type()
            if kind == "PARAM_REQUEST_LIST":
                for index, name in enumerate(self.values):
                    self._param_value(name, index, address)
            elif kind == "PARAM_REQUEST_READ":
                name = mavlink_text(msg.param_id)
                names = list(self.values)
                if msg.param_index >= 0 and msg.param_index < len(names) and not name:
                    name = names[msg.param_index]
                if name in self.values:
                    self._param_value(name, names.index(name), address)
            elif kind == "PARAM_SET":
                name = mavlink_text(msg.param_id)
                if name not in self.values:
                    self.rejected_param_sets += 1
                    continue
                low, high = SIM_PARAMS[name]
                value = float(msg.param_value)
                if math.isfinite(value) and low <= value <= high:
                    self.values[name] = value
                    changed[name] = value
                else:
                    self.rejected_param_sets += 1
                self._param_value(name, list(self.values).index(name), address)
        return changed

    def _param_value(self, name: str, index: int, address) -> None:
        msg = self.endpoint.mav.param_value_encode(name.encode(), float(self.values[name]),
                                                   mavlink.MAV_PARAM_TYPE_REAL32,
                                                   len(self.values), index)
        self.endpoint.send(msg, address)
