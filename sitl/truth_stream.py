"""The SITL's own MAVLink stream: ground truth out, SIM_* parameters in.

Out, to the logger / scenario runner (and to whoever has talked to this port): HEARTBEAT 1 Hz;
ATTITUDE and LOCAL_POSITION_NED in MAVLink's convention (docs/model.md, MAVLink frames);
GLOBAL_POSITION_INT;
NAMED_VALUE_FLOAT for rotor speeds, thrusts, torques, mu, powers, brakes and tether tension.
In: the parameter protocol for the environment, so a scenario or a person can change it mid-run:
    SIM_WIND_SPD  wind speed, m/s (0..60)
    SIM_WIND_DIR  direction the wind comes FROM, deg clockwise from north (meteorological;
                  0 = from the north, which is the model's wind along +X since north = -X)
    SIM_WIND_SHEAR  exponent alpha of the power-law wind profile (0..1; the mean wind at height
                  z is SIM_WIND_SPD (z / z_ref)^alpha); the other profiles ignore it
    SIM_TETHER_FAIL a tether event now (ArduPilot's way of injecting simulated failures): 0 none,
                  1 the tether breaks (for good), 2 the line snags, 3 the winch runs away;
                  0 clears a snag or a runaway
Out-of-range or non-finite PARAM_SETs are answered with the unchanged value, unknown names not
at all (mavlink_io.parameters serves the protocol). The same table is served on the HIL link,
where the flight controller relays it into the vehicle's parameter list; a change made on
either side is announced on the other (PARAM_VALUE).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavlink_io import conventions
from mavlink_io.conventions import model_direction_deg, wind_from_direction_deg
from mavlink_io.endpoint import MavlinkEndpoint, mavlink
from mavlink_io.identity import HOME, SIM_PARAMETERS
from mavlink_io.parameters import ParameterServer

from .truth import Truth

SIM_PARAMS = SIM_PARAMETERS  # names and ranges, defined with the other identities


@dataclass(frozen=True)
class StreamRates:
    attitude_hz: float = 50.0
    position_hz: float = 10.0
    values_hz: float = 5.0
    heartbeat_hz: float = 1.0


class SimParameters:
    """The SIM_* table (a mavlink_io.parameters.ParameterTable)."""

    def __init__(self, wind_speed: float, wind_direction_deg: float,
                 wind_shear: float = 1.0 / 7.0):
        self.values = {"SIM_WIND_SPD": wind_speed,
                       "SIM_WIND_DIR": wind_from_direction_deg(wind_direction_deg),
                       "SIM_WIND_SHEAR": wind_shear, "SIM_TETHER_FAIL": 0.0}

    @property
    def names(self) -> list[str]:
        return list(self.values)

    def get(self, name: str) -> float:
        return float(self.values[name])

    def set(self, name: str, value: float) -> bool:
        low, high = SIM_PARAMS[name]
        if not low <= value <= high or (name == "SIM_TETHER_FAIL" and value != round(value)):
            return False
        self.values[name] = value
        return True


class TruthStream:
    """Publishes truth at its rates; answers the parameter protocol for SIM_* parameters."""

    def __init__(self, endpoint: MavlinkEndpoint, wind_speed: float, wind_direction_deg: float,
                 rates: StreamRates = StreamRates(), home=HOME, system_id: int | None = None,
                 wind_shear: float = 1.0 / 7.0):
        self.endpoint = endpoint
        self.rates = rates
        self.home = home
        self.parameters = SimParameters(wind_speed, wind_direction_deg, wind_shear)
        self.server = ParameterServer(endpoint, self.parameters, system_id=system_id)
        self.listeners: set = set()
        self._next = {"attitude": 0.0, "position": 0.0, "values": 0.0, "heartbeat": 0.0}

    @property
    def rejected_param_sets(self) -> int:
        return self.server.refused_sets

    @property
    def values(self) -> dict[str, float]:
        return self.parameters.values

    @property
    def wind(self) -> tuple[float, float]:
        """(speed m/s, model direction deg) as the parameters now say."""
        return self.values["SIM_WIND_SPD"], model_direction_deg(self.values["SIM_WIND_DIR"])

    @property
    def tether_failure(self) -> int:
        """SIM_TETHER_FAIL: the index of the tether event in identity.TETHER_FAILURES."""
        return int(self.values["SIM_TETHER_FAIL"])

    @property
    def wind_shear(self) -> float:
        """The power-law profile's exponent as the parameters now say."""
        return self.values["SIM_WIND_SHEAR"]

    def send(self, msg) -> None:
        """Sends one message (e.g. a STATUSTEXT) to every listener now."""
        self._send_bytes(self.endpoint.pack(msg))

    def announce(self, name: str) -> None:
        """A SIM_* parameter's PARAM_VALUE to every listener (it changed elsewhere)."""
        targets = set(self.listeners) | ({self.endpoint.remote} if self.endpoint.remote else set())
        for address in targets:
            self.server.send_value(name, address)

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
            self._send_bytes(b"".join(self.endpoint.pack(msg) for msg in due))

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

    def handle(self, messages) -> list[str]:
        """Answers parameter messages; returns the SIM_* parameters that changed."""
        changed = []
        for msg, address, _ in messages:
            self.listeners.add(address)
            name = self.server.handle(msg, address)
            if name is not None:
                changed.append(name)
        return changed
