"""Attitude mode: the station's SET_ATTITUDE_TARGET is the reference, as in the paper."""

from __future__ import annotations

from ..attitude import AttitudeGains
from .base import Mode

PX4_OFFBOARD = 6 << 16  # custom_mode in PX4's layout: main mode 6, the reference comes from outside


def _station_target(target, estimate, gains, state, dt_s):
    return target.attitude_rad, state


ATTITUDE = Mode("attitude", PX4_OFFBOARD, AttitudeGains, _station_target)
