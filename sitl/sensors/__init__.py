"""Sensor models (pure: no sockets, files or clocks; randomness only from a passed Generator).

Each sensor samples the `sitl.truth.Truth` of a physics step and returns a frozen reading in
MAVLink's conventions (FRD body axes, NED, gauss, Pa, deg); `SensorSuite` runs the sensors
registered in `registry.py` on their schedule and returns a `SensorFrame` plus the new
`SensorState`.
"""

from mavlink_io.sensors import BARO_BITS, IMU_BITS, MAG_BITS

from .barometer import (
                        BaroReading,
                        baro_sample,
                        isa_pressure_pa,
                        isa_temperature_k,
                        pressure_altitude,
)
from .gps import GpsReading, gps_sample
from .imu import (
                        ImuReading,
                        ImuState,
                        body_rate_frd,
                        imu_initial_state,
                        imu_sample,
                        specific_force_frd,
)
from .magnetometer import MagReading, mag_sample, ned_to_frd
from .params import BarometerParams, GpsParams, ImuParams, MagnetometerParams, ParameterError
from .registry import SensorParams, describe_sensor_params, sensor_params_from_dict
from .schedule import DueSensors, SensorSchedule, fields_updated_bits
from .suite import SensorFrame, SensorState, SensorSuite, hil_sensor_values

__all__ = [
    "BaroReading", "baro_sample", "isa_pressure_pa", "isa_temperature_k", "pressure_altitude",
    "GpsReading", "gps_sample",
    "ImuReading", "ImuState", "body_rate_frd", "imu_initial_state", "imu_sample",
    "specific_force_frd",
    "MagReading", "mag_sample", "ned_to_frd",
    "BarometerParams", "GpsParams", "ImuParams", "MagnetometerParams", "ParameterError",
    "SensorParams", "describe_sensor_params", "sensor_params_from_dict",
    "BARO_BITS", "IMU_BITS", "MAG_BITS", "DueSensors", "SensorSchedule", "fields_updated_bits",
    "SensorFrame", "SensorState", "SensorSuite", "hil_sensor_values",
]
