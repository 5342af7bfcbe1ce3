"""The offline runner: model and controller in one process, the controller fed the true attitude.

The same scenario drives the full MAVLink chain; offline it is the reference that the chain
must reproduce. Of a scenario's vehicle faults, the brake, tether and winch faults and gusts act
here too (the sensor faults need the sensors: chain runs only). The winch is advanced once per
control period (the SITL: once per physics step). The u_i recorded are the torques the rotors
feel (faults included), as in the chain's truth. The controller is the flight controller's own
autopilot core. Everything is deterministic: no clocks, no random sources in the loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flight_controller.autopilot import Autopilot
from flight_controller.modes import Estimate
from sitl import vehicle_faults
from sitl.model import layout, winch
from sitl.model.model import DivergenceError, Model
from sitl.model.packing import (
    N_OUT_PER_ROTOR,
    OUT_ROTOR,
    OUT_TETHER_TENSION,
    R_MU,
    R_OMEGA,
    R_THRUST,
    wind_vector,
)
from sitl.model.trim import Trim
from sitl.model.turbulence import WindField
from sitl.trim_cache import cached_trim

from .actions import ACTIONS, winch_command
from .interrupt import deferred_interrupt
from .scenario import Scenario

ROTORS = layout.ROTOR_NAMES
WINCH_SIGNALS = ("winch_length_m", "winch_speed_m_s", "winch_tension_n", "winch_power_w",
                 "winch_energy_j", "tether_attached")
SIGNALS = (("t_s", "beta_deg", "beta_ref_deg", "beta_error_deg", "xi_deg", "chi_deg",
            "x_c_m", "y_c_m", "z_c_m")
           + tuple(f"u{i + 1}_nm" for i in range(4))
           + tuple(f"omega_{r}_rad_s" for r in ROTORS)
           + tuple(f"thrust_{r}_n" for r in ROTORS)
           + tuple(f"mu_{r}" for r in ROTORS)
           + ("tension_n", "wind_speed_m_per_s", "z_target_m", "z_error_m")
           + WINCH_SIGNALS)


@dataclass(frozen=True)
class RunResult:
    timeseries: dict  # signal name -> (n,) array, names in SIGNALS
    trim: Trim
    divergence: DivergenceError | None
    final_state: np.ndarray
    interrupted: bool = False  # Ctrl-C: the series ends where the run was


@dataclass
class FlightState:
    """What actions change during a run (gcs_tools/actions.py says which key changes what)."""

    autopilot: Autopilot
    wind_speed: float
    wind_direction: float
    winch: winch.WinchState
    winch_params: object  # sitl.model.params.WinchParams
    tether_attached: bool = True

    def apply(self, changes: dict) -> None:
        for key, value in changes.items():
            ACTIONS[key].offline(self, value)  # the winch keys' do nothing: one command, below
        command = winch_command(changes)
        if command is not None and self.tether_attached:
            self.winch = winch.command(self.winch, self.winch_params, *command)


def _row(t, x, u, out, env: FlightState) -> list:
    beta_ref = math.degrees(env.autopilot.reference_rad[1])
    beta = math.degrees(x[layout.BETA])
    row = [t, beta, beta_ref, beta - beta_ref, math.degrees(x[layout.XI]),
           math.degrees(x[layout.CHI]), x[layout.X_C], x[layout.Y_C], x[layout.Z_C], *u]
    for slot in (R_OMEGA, R_THRUST, R_MU):
        row += [out[OUT_ROTOR + i * N_OUT_PER_ROTOR + slot] for i in range(4)]
    z_target = env.autopilot.altitude_target_m  # NaN until an altitude target or mode
    row += [out[OUT_TETHER_TENSION], env.wind_speed, z_target, x[layout.Z_C] - z_target]
    w = env.winch
    row += [w.length_m, w.speed_m_s, w.tension_n, w.power_w, w.energy_j,
            1.0 if env.tether_attached else 0.0]
    return row


def run_offline(scenario: Scenario,
                progress: Callable[[float, float], None] | None = None) -> RunResult:
    """Trims at the initial reference and flies the scenario; progress(t, beta_deg) is called
    about every simulated second. A divergence or Ctrl-C ends the run early and is returned
    (with what was flown), not raised."""
    with deferred_interrupt() as interrupted:
        return _fly(scenario, progress, interrupted)


def _fly(scenario: Scenario, progress, interrupted: Callable[[], bool]) -> RunResult:
    params = scenario.params
    start = cached_trim(params, scenario.beta_ref_deg, dt=scenario.dt_s)
    model = Model(params)
    autopilot = Autopilot(scenario.gains, scenario.rate_hz,
                          (0.0, math.radians(scenario.beta_ref_deg),
                           math.radians(params.environment.wind_direction_deg)),
                          brakes_nm=start.brakes_nm)
    env = FlightState(autopilot, params.environment.wind_speed_m_per_s,
                      params.environment.wind_direction_deg,
                      winch.initial(params.tether.length_m), params.winch)
    control_dt = 1.0 / scenario.rate_hz
    n_ticks = int(round(scenario.duration_s * scenario.rate_hz))
    record_every = max(1, int(round(scenario.record_interval_s * scenario.rate_hz)))
    progress_every = max(1, int(round(scenario.rate_hz)))
    x, u = start.x, start.brakes_nm
    out = model.evaluate(x, u, wind_vector(env.wind_speed, env.wind_direction))[1]
    weight = model.tether_weight_n_per_m
    env.winch = winch.advance(env.winch, params.winch, out, weight, True, 0.0)  # its tension
    rows = [_row(0.0, x, u, out, env)]
    pending = list(scenario.actions)
    divergence = None
    env_p = params.environment
    field = WindField(env_p.turbulence_sigma_m_per_s, env_p.turbulence_length_m, control_dt,
                      np.random.default_rng([scenario.seed, 1]),
                      split_gust=env_p.wind_profile != "uniform")
    try:
        for tick in range(n_ticks):
            if interrupted():
                break
            t = tick * control_dt
            while pending and pending[0].t_s <= t + 1e-9:
                env.apply(pending.pop(0).changes)
            wind = field.step(env.wind_speed + vehicle_faults.gust_speed(scenario.faults, t),
                              env.wind_direction)
            u = autopilot.update(Estimate(x[layout.ATTITUDE], x[layout.POSITION],
                                          x[layout.VELOCITY], float(out[OUT_TETHER_TENSION])),
                                 control_dt)
            if env.tether_attached and vehicle_faults.tether_broken(scenario.faults, t):
                env.tether_attached = False
            model = model.with_tether(env.winch.length_m, env.tether_attached)
            try:
                applied = vehicle_faults.brakes(scenario.faults, t, u)
                step = model.advance(x, t, scenario.dt_s, scenario.steps_per_control, applied,
                                     wind)
            except DivergenceError as err:
                divergence = err
                break
            x, out = step.x, step.outputs
            env.winch = winch.advance(env.winch, params.winch, out, weight, env.tether_attached,
                                      control_dt, *vehicle_faults.winch_faults(scenario.faults, t))
            if (tick + 1) % record_every == 0:
                rows.append(_row((tick + 1) * control_dt, x, applied, out, env))
            if progress and (tick + 1) % progress_every == 0:
                progress((tick + 1) * control_dt, math.degrees(x[layout.BETA]))
    except KeyboardInterrupt:  # off the main thread, where Ctrl-C cannot be deferred
        return _result(rows, start, divergence, x, True)
    return _result(rows, start, divergence, x, interrupted())


def _result(rows, start, divergence, x, interrupted: bool) -> RunResult:
    table = np.array(rows)
    series = {name: table[:, k] for k, name in enumerate(SIGNALS)}
    return RunResult(series, start, divergence, x, interrupted)
