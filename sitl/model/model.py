"""The vehicle model as a Python object: parameters in, pure functions of (t, x, u, wind) out.

    model = Model(VehicleParams())
    x_dot = model.derivative(0.0, x, u, wind)
    x = model.advance(x, t, dt, n_steps, u, wind)   # compiled RK4, raises DivergenceError

Holding a Model holds no simulation state: every method is a function of its arguments.
`wind` is the mean wind vector at the wind profile's reference height (3,), or that mean and a
gust (6,) (see aerodynamics.py); under the default uniform profile a (3,) mean-plus-gust is the
same thing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import layout
from .aerodynamics import wind_profile_factor
from .derivative import evaluate, generalized_forces
from .integrator import (
    L_MAX_FLAP,
    L_MAX_ROTOR,
    L_MAX_TILT,
    L_MIN_ROTOR,
    N_LIMITS,
    Divergence,
    advance,
    new_memo,
)
from .kinematics import element_positions
from .mechanics import mass_and_bias, momenta, potential_energy
from .packing import (
    N_OUT,
    P_HUB_RADIUS,
    P_TETHER_LENGTH,
    P_TETHER_ON,
    P_TETHER_WEIGHT,
    ModelStatus,
    PackedModel,
    output_names,
    pack,
    wind_vector,
)
from .params import VehicleParams

_STATUS_TEXT = {
    ModelStatus.TETHER_BELOW_GROUND: "tether: vehicle below the ground",
    ModelStatus.TETHER_NOT_CONVERGED: "tether: catenary did not converge",
    ModelStatus.TETHER_INVALID_INPUT: "tether: invalid configuration",
    ModelStatus.INFLOW_NOT_CONVERGED: "aerodynamics: inflow did not converge",
    ModelStatus.MASS_MATRIX_NOT_POSITIVE_DEFINITE: "mechanics: mass matrix not positive definite",
}


class DivergenceError(RuntimeError):
    """The simulation left the model's physical range; carries where and when."""

    def __init__(self, t: float, quantity: str, value: float, limit: str, state: np.ndarray):
        self.t, self.quantity, self.value, self.limit, self.state = t, quantity, value, limit, state
        super().__init__(f"diverged at t = {t:.3f} s: {quantity} = {value:.6g} ({limit})")


@dataclass(frozen=True)
class StepResult:
    """State after `advance`, and the model outputs there (named by `Model.output_names`)."""

    x: np.ndarray
    t: float
    outputs: np.ndarray
    x_dot: np.ndarray  # f at the returned state (accelerations for the sensors)


class Model:
    """The 52-state tethered autogyro (or a reduced variant built from a PackedModel)."""

    def __init__(self, params: VehicleParams | None = None, *, aero: bool = True,
                 tether: bool = True, free: np.ndarray | None = None,
                 packed: PackedModel | None = None):
        self.params = params or VehicleParams()
        self.packed = packed or pack(self.params, aero=aero, tether=tether, free=free)
        self.n_q = len(self.packed.free)
        lim = self.params.limits
        self.limits = np.zeros(N_LIMITS)
        self.limits[L_MAX_FLAP] = math.radians(lim.max_flap_deg)
        self.limits[L_MIN_ROTOR] = lim.min_rotor_speed_rad_per_s
        self.limits[L_MAX_ROTOR] = lim.max_rotor_speed_rad_per_s
        self.limits[L_MAX_TILT] = math.radians(lim.max_tilt_deg)
        env = self.params.environment
        self.default_wind = wind_vector(env.wind_speed_m_per_s, env.wind_direction_deg)
        # advance's last final evaluation (integrator.advance); the kernels hold the GIL, so
        # threads sharing a Model cannot interleave inside one call
        self._memo = None

    def with_tether(self, length_m: float, attached: bool = True) -> Model:
        """The same model with another unstretched tether length (the winch reels it), or with
        no tether at all (it broke). Cheap: the compiled kernels are shared, one array is
        copied; `params` keeps the tether's initial length."""
        k = self.packed
        if length_m == k.p[P_TETHER_LENGTH] and attached == (k.p[P_TETHER_ON] != 0.0):
            return self
        p = k.p.copy()
        p[P_TETHER_LENGTH] = length_m
        if not attached:
            p[P_TETHER_ON] = 0.0
        return Model(self.params, packed=k._replace(p=p))

    @property
    def tether_length_m(self) -> float:
        return float(self.packed.p[P_TETHER_LENGTH])

    @property
    def tether_weight_n_per_m(self) -> float:
        return float(self.packed.p[P_TETHER_WEIGHT])

    @property
    def tether_attached(self) -> bool:
        return self.packed.p[P_TETHER_ON] != 0.0

    # --- the pure functions -------------------------------------------------------------
    def _args(self):
        k = self.packed
        return (k.p, k.hub_pos, k.spin, k.frame_inertia, k.elem_s, k.elem_ds, k.n_blades, k.free)

    def evaluate(self, x, u, wind) -> tuple[np.ndarray, np.ndarray, int]:
        """(x_dot, outputs, status) at state x with brake torques u (Nm) and wind (m/s)."""
        xdot = np.empty(2 * self.n_q)
        out = np.zeros(N_OUT)
        status = evaluate(_f64(x), _f64(u), _f64(wind), *self._args(), xdot, out)
        return xdot, out, status

    def derivative(self, t: float, x, u, wind) -> np.ndarray:
        """x_dot = f(t, x, u, wind); t is accepted for solver interfaces (the model is
        autonomous)."""
        return self.evaluate(x, u, wind)[0]

    def outputs(self, x, u, wind) -> dict[str, float]:
        """The named per-step outputs (rotor speeds, thrusts, mu, tether tension, ...)."""
        return dict(zip(output_names(), self.evaluate(x, u, wind)[1]))

    def mass_matrix(self, q) -> np.ndarray:
        a_mat, _ = self._mass_and_bias(q, np.zeros(self.n_q))
        return a_mat

    def bias(self, q, qd) -> np.ndarray:
        """B(q, q_dot): velocity products and gravity."""
        return self._mass_and_bias(q, qd)[1]

    def _mass_and_bias(self, q, qd):
        k = self.packed
        a_mat = np.empty((self.n_q, self.n_q))
        b_vec = np.empty(self.n_q)
        mass_and_bias(_f64(q), _f64(qd), k.p, k.hub_pos, k.frame_inertia, k.n_blades, a_mat, b_vec)
        return a_mat, b_vec

    def generalized_forces(self, x, u, wind) -> dict[str, np.ndarray]:
        """Q split into 'aero', 'tether', 'brake', plus 'element_forces' (inertial, N)."""
        k = self.packed
        parts = [np.empty(self.n_q) for _ in range(3)]
        out = np.zeros(N_OUT)
        elem = np.zeros((len(k.hub_pos), k.n_blades, len(k.elem_s), 3))
        generalized_forces(_f64(x), _f64(u), _f64(wind), k.p, k.hub_pos, k.spin, k.elem_s,
                           k.elem_ds, k.n_blades, self.n_q, *parts, out, elem)
        return {"aero": parts[0], "tether": parts[1], "brake": parts[2], "element_forces": elem}

    def element_positions(self, q) -> np.ndarray:
        k = self.packed
        return element_positions(_f64(q), k.hub_pos, k.p[P_HUB_RADIUS], k.elem_s, k.n_blades)

    def energy(self, x) -> tuple[float, float]:
        """(kinetic, gravitational potential) energy in J."""
        x = _f64(x)
        q, qd = x[:self.n_q], x[self.n_q:]
        kinetic = 0.5 * qd @ self.mass_matrix(q) @ qd
        k = self.packed
        return kinetic, potential_energy(q, k.p, k.hub_pos, k.n_blades)

    def momenta(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(linear momentum, angular momentum about O) of all bodies."""
        x = _f64(x)
        k = self.packed
        return momenta(x[:self.n_q], x[self.n_q:], k.p, k.hub_pos, k.frame_inertia, k.n_blades)

    # --- integration ----------------------------------------------------------------------
    def advance(self, x, t: float, dt: float, n_steps: int, u, wind) -> StepResult:
        """n_steps of compiled RK4 with constant u and wind; raises DivergenceError."""
        x = _f64(x)
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            j = bad[0]
            raise self._divergence(t, Divergence.NON_FINITE, j, x[j], ModelStatus.OK, x)
        out = np.zeros(N_OUT)
        xdot = np.empty(2 * self.n_q)
        u, wind = _f64(u), _f64(wind)
        memo = self._memo
        if memo is None or memo[1].shape != u.shape or memo[2].shape != wind.shape:
            memo = self._memo = new_memo(2 * self.n_q, u.shape[0], wind.shape[0])
        x_new, t_new, done, code, index, value, status = advance(
            x, float(t), float(dt), int(n_steps), u, wind, *self._args(), self.limits, out,
            xdot, memo)
        if code != Divergence.NONE:
            raise self._divergence(t + done * dt, code, index, value, status, x_new)
        return StepResult(x_new, t_new, out, xdot)

    def _divergence(self, t, code, index, value, status, x) -> DivergenceError:
        names = layout.state_names() if self.n_q == layout.N_Q else [f"x[{j}]" for j in
                                                                     range(2 * self.n_q)]
        lim = self.params.limits
        if code == Divergence.MODEL_STATUS:
            return DivergenceError(t, _STATUS_TEXT.get(status, "model"), value, "model status", x)
        if code == Divergence.NON_FINITE:
            return DivergenceError(t, names[index], value, "not finite", x)
        if code == Divergence.TILT_LIMIT:
            return DivergenceError(t, names[index] + " [deg]", math.degrees(value),
                                   f"|angle| <= {lim.max_tilt_deg} deg", x)
        if code == Divergence.BELOW_GROUND:
            return DivergenceError(t, "z_c [m]", value, "vehicle on the ground: z_c >= 0", x)
        if code == Divergence.ROTOR_SPEED_LIMIT:
            return DivergenceError(t, f"rotor speed sigma*{names[self.n_q + index]} [rad/s]",
                                   value, f"range [{lim.min_rotor_speed_rad_per_s}, "
                                   f"{lim.max_rotor_speed_rad_per_s}] rad/s", x)
        if code == Divergence.FLAP_LIMIT:
            return DivergenceError(t, names[index] + " [deg]", math.degrees(value),
                                   f"|flap| <= {lim.max_flap_deg} deg", x)
        return DivergenceError(t, "state", value, f"code {code}", x)

    def wind_at_height(self, z_m: float, wind) -> np.ndarray:
        """The wind vector (3,) at height z_m for a kernel wind (3,) or (mean, gust) (6,)."""
        wind = _f64(wind)
        if wind.shape == (3,) and self.params.environment.wind_profile == "uniform":
            return wind
        at_z = wind[:3] * wind_profile_factor(float(z_m), self.packed.p)
        return at_z + wind[3:6] if wind.shape == (6,) else at_z

    def output_names(self) -> list[str]:
        return output_names()


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)
