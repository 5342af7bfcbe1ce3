"""The ground truth after each physics step: one struct that every sensor and stream reads.

(ArduPilot's SIM_Aircraft pattern: the vehicle's update fills one truth struct; sensors sample
it, add their errors and never touch the model.) Everything is in the model's frames; the
MAVLink-facing code converts with `mavlink_io.conventions`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import layout
from .model.kinematics import rotation_and_body_rate
from .model.model import StepResult
from .model.packing import (
    N_OUT_PER_ROTOR,
    OUT_ROTOR,
    OUT_TETHER_ANGLE,
    OUT_TETHER_H,
    OUT_TETHER_TENSION,
    OUT_TETHER_V,
    R_AERO_POWER,
    R_BRAKE_POWER,
    R_MU,
    R_OMEGA,
    R_THRUST,
    R_TORQUE,
)
from .model.winch import WinchState


@dataclass(frozen=True)
class Truth:
    t_s: float
    x: np.ndarray  # (52,) the state
    position_m: np.ndarray  # C in inertial X, Y, Z (Z up), from the anchor
    velocity_m_s: np.ndarray  # of C, inertial
    acceleration_m_s2: np.ndarray  # of C, inertial (includes the blade-passage vibration)
    c_f: np.ndarray  # (3, 3) inertial -> frame; rows x2, y2, z2
    omega_body_rad_s: np.ndarray  # frame angular velocity in frame axes (x2, y2, z2)
    attitude_rad: np.ndarray  # (xi, beta, chi)
    outputs: np.ndarray  # the model's per-step outputs (packing.output_names)
    wind_m_s: np.ndarray  # the wind vector that acted during the step
    brakes_nm: np.ndarray  # u_1..u_4 that acted during the step
    winch: WinchState | None = None  # the ground winch after the step (None: no winch run)
    tether_attached: bool = True

    def rotor(self, slot: int) -> np.ndarray:
        """One output slot (packing.R_*) for the four rotors."""
        return self.outputs[OUT_ROTOR + np.arange(4) * N_OUT_PER_ROTOR + slot]

    @property
    def rotor_speeds_rad_s(self) -> np.ndarray:
        return self.rotor(R_OMEGA)

    @property
    def tether_tension_n(self) -> float:
        return float(self.outputs[OUT_TETHER_TENSION])

    def named_values(self) -> dict[str, float]:
        """Short names (<= 10 characters, for NAMED_VALUE_FLOAT) of the per-step outputs."""
        values = {"TETHER_T": self.tether_tension_n,
                  "TETHER_H": float(self.outputs[OUT_TETHER_H]),
                  "TETHER_V": float(self.outputs[OUT_TETHER_V]),
                  "TETHER_ANG": math.degrees(self.outputs[OUT_TETHER_ANGLE])}
        for name, slot in (("OMEGA", R_OMEGA), ("THRUST", R_THRUST), ("TORQUE", R_TORQUE),
                           ("MU", R_MU), ("P_AERO", R_AERO_POWER), ("P_BRAKE", R_BRAKE_POWER)):
            for r, value in zip(layout.ROTOR_NAMES, self.rotor(slot)):
                values[f"{name}_{r}"] = float(value)
        for i, value in enumerate(self.brakes_nm):
            values[f"U{i + 1}"] = float(value)
        if self.winch is not None:
            w = self.winch
            values.update(WINCH_L=w.length_m, WINCH_V=w.speed_m_s, WINCH_T=w.tension_n,
                          WINCH_P=w.power_w, WINCH_E=w.energy_j,
                          TETHER_ON=1.0 if self.tether_attached else 0.0)
        return values


def truth_from_step(step: StepResult, wind, brakes, winch: WinchState | None = None,
                    tether_attached: bool = True) -> Truth:
    x = step.x
    q = x[: layout.N_Q]
    attitude = rotation_and_body_rate(q, layout.q_dot_of(x))  # the model's own kinematics
    return Truth(step.t, x, x[layout.POSITION].copy(), x[layout.VELOCITY].copy(),
                 step.x_dot[layout.VELOCITY].copy(), attitude[:9].reshape(3, 3),
                 attitude[9:], q[layout.ATTITUDE].copy(), step.outputs,
                 np.asarray(wind, dtype=float), np.asarray(brakes, dtype=float), winch,
                 tether_attached)
