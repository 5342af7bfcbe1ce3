"""Names of the 26 generalized coordinates and 52 states, in the paper's order (Eq. gen_coord).

q = [x_c, y_c, z_c, xi, beta, chi, psi_1, theta_A1..theta_A4, psi_2, theta_B1..B4,
     psi_3, theta_D1..D4, psi_4, theta_E1..E4];  x = [q, q_dot].

This is the one module that knows index arithmetic; everything else asks it.
"""

from __future__ import annotations

import numpy as np

from mavlink_io.identity import ROTOR_NAMES  # the vehicle's identity, defined once

N_ROTORS = 4
BLADES_PER_ROTOR = 4
N_FRAME = 6  # x_c, y_c, z_c, xi, beta, chi
N_PER_ROTOR = 1 + BLADES_PER_ROTOR
N_Q = N_FRAME + N_ROTORS * N_PER_ROTOR  # 26
N_X = 2 * N_Q  # 52

X_C, Y_C, Z_C, XI, BETA, CHI = range(N_FRAME)
POSITION = slice(0, 3)  # x_c, y_c, z_c in q (and in x)
ATTITUDE = slice(3, 6)  # xi, beta, chi in q (and in x)
VELOCITY = slice(N_Q, N_Q + 3)  # x_c_dot, y_c_dot, z_c_dot in x
FRAME_RATES = slice(N_Q, N_Q + N_FRAME)  # the frame's six coordinate rates in x

#: Spin direction sigma_i: longitudinal rotors (A, B) turn with psi_dot > 0, lateral (D, E) < 0.
SPIN_SIGN = np.array([1.0, 1.0, -1.0, -1.0])


def psi_index(rotor: int) -> int:
    """Index in q of rotor `rotor`'s azimuth psi (rotor 0..3 = A, B, D, E)."""
    return N_FRAME + rotor * N_PER_ROTOR


def theta_index(rotor: int, blade: int) -> int:
    """Index in q of the flap angle of blade `blade` (0..3) of rotor `rotor` (0..3)."""
    return psi_index(rotor) + 1 + blade


PSI = np.array([psi_index(i) for i in range(N_ROTORS)])
PSI_DOT = N_Q + PSI  #: indices in x of the four rotor speeds psi_dot
THETA = np.array([[theta_index(i, n) for n in range(BLADES_PER_ROTOR)] for i in range(N_ROTORS)])


def coordinate_names() -> list[str]:
    """Plain-ASCII names of q in order, e.g. 'x_c', 'psi_1', 'theta_A1'."""
    names = ["x_c", "y_c", "z_c", "xi", "beta", "chi"]
    for i, rotor in enumerate(ROTOR_NAMES):
        names.append(f"psi_{i + 1}")
        names.extend(f"theta_{rotor}{n + 1}" for n in range(BLADES_PER_ROTOR))
    return names


def state_names() -> list[str]:
    """Names of the 52 states: q then q_dot ('x_c_dot', ...)."""
    q = coordinate_names()
    return q + [name + "_dot" for name in q]


def q_dot_of(x: np.ndarray) -> np.ndarray:
    """The velocities q_dot (a view) of a state x."""
    return x[..., N_Q:]


def rotor_speeds(x: np.ndarray) -> np.ndarray:
    """Omega_i = sigma_i psi_dot_i (rad/s), positive when each rotor turns its own way."""
    return q_dot_of(x)[..., PSI] * SPIN_SIGN
