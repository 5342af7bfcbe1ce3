"""Linear models of the periodic flight: multiblade (Coleman) averaging and Floquet multipliers.

At an equilibrium (sitl.model.trim: frame at rest on the tether, rotors in periodic
autorotation, the steady brakes u0) the open-loop plant x_dot = f(x, u) is linearized along the
rotors' orbit. The flaps theta_n of each rotor's four blades at azimuths psi_n = psi + n pi/2 are
replaced by the multiblade coordinates (the Coleman transform)

    theta_n = beta_0 + beta_1c cos psi_n + beta_1s sin psi_n + beta_d (-1)^n,

so delta x = T(t) z; then z_dot = P (J T - T_dot) z + P J_u u with P = T^+, J = df/dx and
J_u = df/du by central finite differences at samples of the orbit, and Hann-weighted averages
over AVERAGED_REVOLUTIONS of rotor A give the LTI model (A, B). The rotor azimuths are left out
(a rotor's phase is neutral: averaged over a revolution the dynamics do not depend on it); the
rotor speeds stay. The four rotors turn at slightly different speeds, so the orbit is
quasi-periodic: the average is over time, the Floquet monodromy over one revolution of rotor A
(finite differences of the full 52-state model), and its multipliers are compared with
exp(lambda T_A) of the averaged model.

Inputs: the four braking torques (Nm). Outputs: xi, beta, chi (rad), x_c, y_c, z_c (m) and the
tether tension (N), all as deviations from the equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from sitl.model import layout
from sitl.model.model import Model
from sitl.model.packing import wind_vector
from sitl.model.params import VehicleParams
from sitl.model.trim import Trim
from sitl.trim_cache import cached_trim

AVERAGED_REVOLUTIONS = 4
SAMPLES_PER_REVOLUTION = 32
MULTIBLADE = ("0", "1c", "1s", "d")
OUTPUT_NAMES = ("xi", "beta", "chi", "x_c", "y_c", "z_c", "tension")
INPUT_NAMES = ("u_1", "u_2", "u_3", "u_4")
_FD_STEP = {"position": 1e-3, "angle": 1e-5, "rate": 1e-4}


@dataclass(frozen=True)
class LinearModel:
    """z_dot = A z + B u, y = C z + D u, all deviations from the equilibrium."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    rotor_period_s: float  # one revolution of rotor A

    def save(self, path) -> None:
        np.savez(path, A=self.a, B=self.b, C=self.c, D=self.d,
                 state_names=np.array(self.state_names), input_names=np.array(self.input_names),
                 output_names=np.array(self.output_names), rotor_period_s=self.rotor_period_s)


# --- the multiblade transform ---------------------------------------------------------------
def _coleman_rows(azimuth: float):
    """(c, c', c''): the basis (1, cos, sin, (-1)^n) at the blades of a rotor at `azimuth`, and
    its first two derivatives in azimuth; each (4 blades, 4 coordinates)."""
    psi = azimuth + 0.5 * math.pi * np.arange(layout.BLADES_PER_ROTOR)
    alt = (-1.0) ** np.arange(layout.BLADES_PER_ROTOR)
    zero = np.zeros(layout.BLADES_PER_ROTOR)
    c0 = np.column_stack([np.ones_like(psi), np.cos(psi), np.sin(psi), alt])
    c1 = np.column_stack([zero, -np.sin(psi), np.cos(psi), zero])
    c2 = np.column_stack([zero, -np.cos(psi), -np.sin(psi), zero])
    return c0, c1, c2


def multiblade_state_names() -> tuple[str, ...]:
    """The 52 multiblade states: frame, then per rotor (psi, beta_0, beta_1c, beta_1s, beta_d),
    then their rates (the rotor's rate named omega)."""
    frame = list(layout.coordinate_names()[: layout.N_FRAME])
    rotors = [[f"psi_{r}"] + [f"beta_{k}_{r}" for k in MULTIBLADE] for r in layout.ROTOR_NAMES]
    rates = [[f"omega_{r}"] + [f"beta_{k}_{r}_dot" for k in MULTIBLADE]
             for r in layout.ROTOR_NAMES]
    return tuple(frame + sum(rotors, []) + [n + "_dot" for n in frame] + sum(rates, []))


def _multiblade(x: np.ndarray, i: int):
    """(beta, beta_dot) (4,) each: rotor i's multiblade flaps and their rates at state x."""
    c0, c1, _ = _coleman_rows(x[layout.PSI[i]])
    beta = np.linalg.solve(c0, x[layout.THETA[i]])
    theta_dot = x[layout.N_Q + layout.THETA[i]]
    beta_dot = np.linalg.solve(c0, theta_dot - x[layout.PSI_DOT[i]] * c1 @ beta)
    return beta, beta_dot


def transform(x: np.ndarray) -> np.ndarray:
    """T = dx/dz at state x: delta x = T delta z. The multiblade coordinates share the
    state's index layout (psi_i and the four flaps of rotor i in its slots), so T is the
    identity outside the rotors' blocks."""
    t_mat = np.eye(layout.N_X)
    for i in range(layout.N_ROTORS):
        rate = x[layout.PSI_DOT[i]]
        c0, c1, c2 = _coleman_rows(x[layout.PSI[i]])
        beta, beta_dot = _multiblade(x, i)
        th, thd = layout.THETA[i], layout.N_Q + layout.THETA[i]
        psi, psi_dot = layout.PSI[i], layout.PSI_DOT[i]
        t_mat[np.ix_(th, th)] = c0
        t_mat[np.ix_(thd, thd)] = c0
        t_mat[np.ix_(thd, th)] = rate * c1
        t_mat[th, psi] = c1 @ beta
        t_mat[thd, psi] = c1 @ beta_dot + rate * (c2 @ beta)
        t_mat[thd, psi_dot] = c1 @ beta
    return t_mat


# --- Jacobians along the orbit --------------------------------------------------------------
def _step_sizes() -> np.ndarray:
    h = np.full(layout.N_X, _FD_STEP["rate"])
    h[layout.POSITION] = _FD_STEP["position"]
    h[3:layout.N_Q] = _FD_STEP["angle"]
    return h


def jacobians(model: Model, x, u, wind, columns) -> tuple[np.ndarray, np.ndarray]:
    """(df/dx[:, columns], df/du) at (x, u) by central differences (f is affine in u)."""
    h = _step_sizes()
    j_x = np.empty((layout.N_X, len(columns)))
    for k, col in enumerate(columns):
        dx = np.zeros(layout.N_X)
        dx[col] = h[col]
        j_x[:, k] = (model.derivative(0.0, x + dx, u, wind)
                     - model.derivative(0.0, x - dx, u, wind)) / (2.0 * h[col])
    j_u = np.empty((layout.N_X, layout.N_ROTORS))
    for k in range(layout.N_ROTORS):
        du = np.zeros(layout.N_ROTORS)
        du[k] = 0.1
        j_u[:, k] = (model.derivative(0.0, x, u + du, wind)
                     - model.derivative(0.0, x, u - du, wind)) / (2.0 * du[k])
    return j_x, j_u


def orbit(params: VehicleParams, start: Trim, n_samples: int, dt: float) -> np.ndarray:
    """(n_samples, 52) states along the rotors' periodic orbit: frame held at the equilibrium,
    rotors turning at the steady brakes."""
    held = Model(params, free=_held_mask())
    wind = wind_vector(params.environment.wind_speed_m_per_s,
                       params.environment.wind_direction_deg)
    states = [start.x]
    for _ in range(n_samples - 1):
        states.append(held.advance(states[-1], 0.0, dt, 1, start.brakes_nm, wind).x)
    return np.array(states)


def _transform_rate(x, x_dot, eps: float = 1e-4) -> np.ndarray:
    """dT/dt along the orbit: T's derivative in the direction of x_dot."""
    return (transform(x + eps * x_dot) - transform(x - eps * x_dot)) / (2.0 * eps)


def reduced_indices() -> np.ndarray:
    """The multiblade states the linear model keeps: all but the rotor azimuths."""
    return np.array([j for j in range(layout.N_X) if j not in set(layout.PSI)])


def averaged_model(params: VehicleParams, start: Trim) -> tuple[LinearModel, np.ndarray]:
    """(the multiblade-averaged LTI model at the equilibrium `start`, the averaged full 52 x 52
    multiblade matrix, azimuths included, whose azimuth columns should be ~0)."""
    model, held = Model(params), Model(params, free=_held_mask())
    wind = model.default_wind
    period = 2.0 * math.pi / abs(start.x[layout.PSI_DOT[0]])
    n = AVERAGED_REVOLUTIONS * SAMPLES_PER_REVOLUTION
    states = orbit(params, start, n, period / SAMPLES_PER_REVOLUTION)
    weights = np.sin(math.pi * (np.arange(n) + 0.5) / n) ** 2
    weights /= weights.sum()
    a_sum, b_sum = np.zeros((layout.N_X, layout.N_X)), np.zeros((layout.N_X, layout.N_ROTORS))
    for w, x in zip(weights, states):
        t_mat = transform(x)
        t_dot = _transform_rate(x, held.derivative(0.0, x, start.brakes_nm, wind))
        t_inv = np.linalg.inv(t_mat)
        j_x, j_u = jacobians(model, x, start.brakes_nm, wind, range(layout.N_X))
        a_sum += w * t_inv @ (j_x @ t_mat - t_dot)
        b_sum += w * t_inv @ j_u
    keep = reduced_indices()
    names = multiblade_state_names()
    c_mat = output_matrix(model, start, wind)[:, keep]
    linear = LinearModel(a_sum[np.ix_(keep, keep)], b_sum[keep], c_mat,
                         np.zeros((len(OUTPUT_NAMES), layout.N_ROTORS)),
                         tuple(names[j] for j in keep), INPUT_NAMES, OUTPUT_NAMES, period)
    return linear, a_sum


def _held_mask() -> np.ndarray:
    free = np.ones(layout.N_Q)
    free[: layout.N_FRAME] = 0.0
    return free


def output_matrix(model: Model, start: Trim, wind) -> np.ndarray:
    """C on the 52 multiblade states: attitude and position picked, the tension's gradient."""
    c_mat = np.zeros((len(OUTPUT_NAMES), layout.N_X))
    for k, j in enumerate((layout.XI, layout.BETA, layout.CHI, layout.X_C, layout.Y_C,
                           layout.Z_C)):
        c_mat[k, j] = 1.0
    u = start.brakes_nm
    for j in range(3):
        dx = np.zeros(layout.N_X)
        dx[j] = _FD_STEP["position"]
        up = model.outputs(start.x + dx, u, wind)["tether.tension_n"]
        down = model.outputs(start.x - dx, u, wind)["tether.tension_n"]
        c_mat[-1, j] = (up - down) / (2.0 * dx[j])
    return c_mat


# --- modes -----------------------------------------------------------------------------------
_SCALE = {"position": 10.0, "angle": 0.01, "flap": 0.01, "omega": 0.2}  # 10 m ~ 10 mrad of tether
_FRAME_LABELS = ("tether pendulum, along wind", "lateral pendulum", "tether pendulum, vertical",
                 "roll", "pitch", "yaw")
_FLAP_LABELS = {"0": "coning", "1c": "cyclic flap", "1s": "cyclic flap", "d": "differential flap"}


@dataclass(frozen=True)
class Mode:
    eigenvalue: complex
    name: str
    participation: tuple[tuple[str, float], ...]  # (state, share) of the largest three

    @property
    def frequency_hz(self) -> float:
        return abs(self.eigenvalue.imag) / (2.0 * math.pi)

    @property
    def period_s(self) -> float:
        return math.inf if self.eigenvalue.imag == 0.0 else 1.0 / self.frequency_hz

    @property
    def damping_ratio(self) -> float:
        size = abs(self.eigenvalue)
        return 1.0 if size == 0.0 else -self.eigenvalue.real / size


def _coordinate_groups(names):
    """(state index, kind, rotor or "", scale) for the states a mode is named from: positions,
    angles, multiblade flaps and rotor speeds (rates of displacements repeat them)."""
    groups = []
    for j, name in enumerate(names):
        if j < layout.N_FRAME:
            kind = "position" if j < 3 else "angle"
            groups.append((j, _FRAME_LABELS[j], "", _SCALE[kind]))
        elif name.startswith("beta_") and not name.endswith("_dot"):
            _, k, rotor = name.split("_")
            groups.append((j, _FLAP_LABELS[k], rotor, _SCALE["flap"]))
        elif name.startswith("omega_"):
            groups.append((j, "rotor speed", name[-1], _SCALE["omega"]))
    return groups


def _label(kind: str, rotor_shares: dict[str, float]) -> str:
    """kind, with the rotor when one rotor carries most of it ("cyclic flap A"), or the plural
    for the rotor states of several rotors ("rotor speeds")."""
    if not any(rotor_shares):
        return kind
    rotor, share = max(rotor_shares.items(), key=lambda item: item[1])
    if share > 0.6 * sum(rotor_shares.values()):
        return f"{kind} {rotor}"
    return kind + "s" if kind == "rotor speed" else kind + ", all rotors"


def name_mode(vector: np.ndarray, names) -> tuple[str, tuple[tuple[str, float], ...]]:
    """A name from the eigenvector's dominant coordinates (scaled: 10 m ~ 0.01 rad ~ 0.2 rad/s):
    the largest kind of motion, and the second if it carries at least half as much; and the
    three largest single shares."""
    groups = _coordinate_groups(names)
    size = np.array([abs(vector[j]) / scale for j, _, _, scale in groups])
    share = size / size.sum()
    kinds: dict[str, dict[str, float]] = {}
    for (_, kind, rotor, _), s in zip(groups, share):
        kinds.setdefault(kind, {})
        kinds[kind][rotor] = kinds[kind].get(rotor, 0.0) + s
    ranked = sorted(kinds, key=lambda k: sum(kinds[k].values()), reverse=True)
    label = _label(ranked[0], kinds[ranked[0]])
    if len(ranked) > 1 and sum(kinds[ranked[1]].values()) >= 0.5 * sum(kinds[ranked[0]].values()):
        label += " + " + _label(ranked[1], kinds[ranked[1]])
    top = np.argsort(share)[::-1][:3]
    return label, tuple((str(names[groups[k][0]]), float(share[k])) for k in top)


def modes(a: np.ndarray, names) -> list[Mode]:
    """One Mode per eigenvalue (one of each complex pair, Im >= 0), slowest first."""
    values, vectors = np.linalg.eig(a)
    found = []
    for k in np.argsort(np.abs(values)):
        if values[k].imag < 0.0:
            continue
        label, part = name_mode(vectors[:, k], names)
        found.append(Mode(complex(values[k]), label, part))
    return found


def write_modes_csv(path, found: list[Mode]) -> None:
    lines = ["eigenvalue_real_1_per_s,eigenvalue_imag_rad_per_s,frequency_hz,period_s,"
             "damping_ratio,name,dominant_states"]
    for m in found:
        part = " ".join(f"{n}:{s:.2f}" for n, s in m.participation)
        lines.append(f"{m.eigenvalue.real:.6g},{m.eigenvalue.imag:.6g},{m.frequency_hz:.6g},"
                     f"{m.period_s:.6g},{m.damping_ratio:.4f},{m.name},{part}")
    path.write_text("\n".join(lines) + "\n")


# --- Floquet -----------------------------------------------------------------------------------
def floquet_multipliers(params: VehicleParams, start: Trim, steps: int = 64) -> np.ndarray:
    """Eigenvalues of the monodromy matrix over one revolution of rotor A: central finite
    differences of the full 52-state flow (the rotors' azimuths included: their multipliers
    are 1, a neutral phase)."""
    model = Model(params)
    wind = model.default_wind
    period = 2.0 * math.pi / abs(start.x[layout.PSI_DOT[0]])
    dt = period / steps
    h = _step_sizes()
    phi = np.empty((layout.N_X, layout.N_X))
    for j in range(layout.N_X):
        dx = np.zeros(layout.N_X)
        dx[j] = h[j]
        up = model.advance(start.x + dx, 0.0, dt, steps, start.brakes_nm, wind).x
        down = model.advance(start.x - dx, 0.0, dt, steps, start.brakes_nm, wind).x
        phi[:, j] = (up - down) / (2.0 * h[j])
    return np.linalg.eigvals(phi)


# --- validation: a brake pulse, linear against nonlinear ---------------------------------------
@dataclass(frozen=True)
class PulseComparison:
    t: np.ndarray
    linear: np.ndarray  # (n, outputs)
    nonlinear: np.ndarray  # (n, outputs): pulse run minus unpulsed run
    max_error_percent: float  # over the outputs, relative to each output's peak
    worst_output: str


def _nonlinear_outputs(model: Model, x0, u_of_t, t, dt, wind) -> np.ndarray:
    rows, x = [], x0
    for k in range(len(t)):
        rows.append(_outputs_of(model, x, u_of_t(t[k]), wind))
        if k + 1 < len(t):
            steps = int(round((t[k + 1] - t[k]) / dt))
            x = model.advance(x, t[k], dt, steps, u_of_t(t[k]), wind).x
    return np.array(rows)


def _outputs_of(model: Model, x, u, wind) -> np.ndarray:
    tension = model.outputs(x, u, wind)["tether.tension_n"]
    return np.concatenate([x[layout.ATTITUDE], x[layout.POSITION], [tension]])


def _linear_response(lm: LinearModel, u_of_t, t) -> np.ndarray:
    """Zero-order hold on the sample grid t (uniform), from z = 0."""
    n_z, n_u = lm.b.shape
    step = t[1] - t[0]
    block = np.zeros((n_z + n_u, n_z + n_u))
    block[:n_z, :n_z], block[:n_z, n_z:] = lm.a, lm.b
    e = expm(block * step)
    phi, gamma = e[:n_z, :n_z], e[:n_z, n_z:]
    z, rows = np.zeros(n_z), []
    for k in range(len(t)):
        rows.append(lm.c @ z)
        z = phi @ z + gamma @ u_of_t(t[k])
    return np.array(rows)


def pulse_comparison(params: VehicleParams, start: Trim, lm: LinearModel, *, rotor: int = 0,
                     torque_nm: float = -0.05, width_s: float = 2.0, horizon_s: float = 30.0,
                     sample_s: float = 0.1, dt: float = 0.01) -> PulseComparison:
    """The response of the outputs to a brake pulse on `rotor`: the linear model's against the
    nonlinear model's (the pulsed run less the unpulsed one, which removes the drift of an
    equilibrium that is not exactly periodic)."""
    model = Model(params)
    wind = model.default_wind
    t = np.arange(0.0, horizon_s + 1e-9, sample_s)
    u0 = start.brakes_nm

    def pulse(time_s):
        du = np.zeros(layout.N_ROTORS)
        du[rotor] = torque_nm if time_s < width_s - 1e-9 else 0.0
        return du

    base = _nonlinear_outputs(model, start.x, lambda _t: u0, t, dt, wind)
    pulsed = _nonlinear_outputs(model, start.x, lambda s: u0 + pulse(s), t, dt, wind)
    nonlinear = pulsed - base
    linear = _linear_response(lm, pulse, t)
    peak = np.abs(nonlinear).max(axis=0)
    error = np.abs(linear - nonlinear).max(axis=0) / np.where(peak > 0, peak, np.inf)
    worst = int(np.argmax(error))
    return PulseComparison(t, linear, nonlinear, float(100.0 * error[worst]),
                           lm.output_names[worst])


# --- the paper's attitude loops around the linear model ------------------------------------------
@dataclass(frozen=True)
class PaperGains:
    """The paper's PI gains (docs/model.md section 8), Nm/rad and Nm/(rad s). The flight
    controller's AttitudeGains holds the same defaults; analysis may not import it
    (tests/test_layering.py), so tests/test_linearize.py checks that the two agree."""

    kp_beta: float = 100.0
    ki_beta: float = 2.0
    kp_xi: float = 100.0
    ki_xi: float = 2.0
    kp_chi: float = 25.0
    ki_chi: float = 2.0


def closed_loop(lm: LinearModel, gains: PaperGains = PaperGains()) -> tuple[np.ndarray, tuple]:
    """(A_cl, state names): the model with the paper's PI loops on its active branches.

    Linearized at the equilibrium: u_1 = Kp e_beta + Ki I_beta (the branch that holds the
    steady braking, u_2 idle); roll shared half and half on u_3 and -u_4 (the law is odd in the
    roll error, its even part has no first harmonic); yaw on the lateral pair (u_yaw < 0 at the
    equilibrium: u_3, u_4 += u_yaw / 2). Integrator states I_beta, I_xi, I_chi; e = -delta angle.
    """
    n_z = lm.a.shape[0]
    g = gains
    # u = K_angle * (xi, beta, chi) + K_int * (I_beta, I_xi, I_chi)
    k_angle = np.zeros((layout.N_ROTORS, 3))
    k_int = np.zeros((layout.N_ROTORS, 3))
    k_angle[0, 1], k_int[0, 0] = -g.kp_beta, g.ki_beta
    for rotor, sign in ((2, 0.5), (3, -0.5)):
        k_angle[rotor, 0], k_int[rotor, 1] = -sign * g.kp_xi, sign * g.ki_xi
        k_angle[rotor, 2], k_int[rotor, 2] = -0.5 * g.kp_chi, 0.5 * g.ki_chi
    attitude = lm.c[:3]  # (xi, beta, chi) from z
    a_cl = np.zeros((n_z + 3, n_z + 3))
    a_cl[:n_z, :n_z] = lm.a + lm.b @ k_angle @ attitude
    a_cl[:n_z, n_z:] = lm.b @ k_int
    a_cl[n_z:, :n_z] = -attitude[[1, 0, 2]]  # I_beta, I_xi, I_chi integrate -beta, -xi, -chi
    names = lm.state_names + ("I_beta", "I_xi", "I_chi")
    return a_cl, names


def operating_point(params: VehicleParams, beta_deg: float) -> Trim:
    """The equilibrium the linear model is taken at (the trim's rotor balance on the tether)."""
    return cached_trim(params, beta_deg)
