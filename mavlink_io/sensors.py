"""The vehicle's sensors as the HIL link carries them: one description per sensor.

Everything that depends on which sensors exist is derived from `SENSORS`: the SITL's schedule
and HIL_SENSOR bits, the targets of sensor faults, and the flight controller's finite-value and
health checks. Adding a sensor is its model in `sitl/sensors/` (with its registration there)
and one `SensorSpec` here.

HIL_SENSOR.fields_updated (MAVLink's HIL_SENSOR_UPDATED_FLAGS) has bit i for the i-th field of
`HIL_SENSOR_FIELDS`: 0x3F the IMU, 0x1C0 the magnetometer, 0x1E00 the barometer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

HIL_SENSOR_FIELDS = ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "xmag", "ymag", "zmag",
                     "abs_pressure", "diff_pressure", "pressure_alt", "temperature")


def hil_bits(field_names) -> int:
    """fields_updated bits of HIL_SENSOR fields."""
    bits = 0
    for name in field_names:
        bits |= 1 << HIL_SENSOR_FIELDS.index(name)
    return bits


@dataclass(frozen=True)
class SensorSpec:
    """One sensor on the HIL link.

    message: the HIL message that carries it. fields: the message fields it fills (for
    HIL_SENSOR, the ones its fields_updated bits name). watched: the fields whose values the
    flight controller checks (finite, changing); a reading that repeats stuck_samples times in
    a row is stuck, none fresh for stale_s simulated seconds means the sensor is out.
    """

    name: str
    message: str
    fields: tuple[str, ...]
    watched: tuple[str, ...]
    stuck_samples: int
    stale_s: float
    #: its fields_updated bits in HIL_SENSOR (0 for a sensor carried by another message)
    bits: int = field(init=False)
    #: the bits that say a HIL_SENSOR carries a fresh reading of it
    fresh_bits: int = field(init=False)

    def __post_init__(self) -> None:  # computed once: the flight controller reads them per sample
        in_hil_sensor = self.message == "HIL_SENSOR"
        object.__setattr__(self, "bits", hil_bits(self.fields) if in_hil_sensor else 0)
        object.__setattr__(self, "fresh_bits", hil_bits(self.watched) if in_hil_sensor else 0)


SENSORS = (
    SensorSpec("imu", "HIL_SENSOR", HIL_SENSOR_FIELDS[0:6], HIL_SENSOR_FIELDS[0:6],
               stuck_samples=25, stale_s=0.1),  # 0.1 s at 250 Hz
    SensorSpec("magnetometer", "HIL_SENSOR", HIL_SENSOR_FIELDS[6:9], HIL_SENSOR_FIELDS[6:9],
               stuck_samples=10, stale_s=0.5),
    SensorSpec("barometer", "HIL_SENSOR", HIL_SENSOR_FIELDS[9:13],
               ("abs_pressure", "pressure_alt"), stuck_samples=10, stale_s=0.5),
    SensorSpec("gps", "HIL_GPS", ("lat", "lon", "alt", "vn", "ve", "vd"),
               ("lat", "lon", "alt", "time_usec"), stuck_samples=10**9, stale_s=2.0),
)
SENSOR_NAMES = tuple(s.name for s in SENSORS)
BY_NAME = {s.name: s for s in SENSORS}
HIL_SENSOR_SPECS = tuple(s for s in SENSORS if s.message == "HIL_SENSOR")
IMU_BITS = BY_NAME["imu"].bits  # 0x3F
MAG_BITS = BY_NAME["magnetometer"].bits  # 0x1C0
BARO_BITS = BY_NAME["barometer"].bits  # 0x1E00
