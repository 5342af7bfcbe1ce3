"""The ground winch at the anchor O: the unstretched tether length l_t as a time-varying input.

A pure model (no MAVLink, no clocks): `step` advances the winch by dt given the tension at the
drum; the SITL calls it once per physics step, the offline runner once per control period, and
each hands the length to the catenary (Model.with_tether). The speed is positive paying out
(the tether lengthens).

    relaxed          the motor freewheels: the tension pulls the line out, at up to max speed
    relative_length  reel by a signed length at a rate (trapezoidal: it slows to stop there)
    rate             reel at a signed rate
    lock             the brake holds: the speed ramps to zero
Limits, in every action: |speed| <= max_speed, |acceleration| <= max_acceleration; the line
does not move beyond min_length (retracted) or max_length (the drum's capacity); above
tension_limit the slip clutch pays out at slip_gain * (T - limit) at once (a tension the winch
will not hold). Faults: a snag holds the length whatever the winch does (the drum stops); a
runaway pays out at max speed whatever is commanded (after it, a relative_length reels back
to its target). The mechanical power made is P = T v (T the tension at the drum, v the line speed;
positive paying out: the generator brakes the drum), the electrical P_e = eta P made, P / eta
taken when motoring. (docs/winch.md)
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .packing import OUT_TETHER_H, OUT_TETHER_V

ACTIONS = ("relaxed", "relative_length", "rate", "lock")  # MAVLink WINCH_ACTIONS 0..3, in order


class WinchState(NamedTuple):
    """The winch after a step (immutable: a NamedTuple, built every physics step, is three
    times cheaper than a frozen dataclass)."""

    length_m: float  # unstretched tether length l_t
    speed_m_s: float = 0.0  # dl_t/dt, positive paying out
    action: str = "lock"
    target_length_m: float = math.nan  # relative_length: where it stops
    rate_m_s: float = 0.0  # relative_length and rate: the commanded speed (signed for rate)
    energy_j: float = 0.0  # mechanical energy made, integral of T v dt
    electrical_energy_j: float = 0.0  # at the generator's terminals (negative: taken)
    tension_n: float = 0.0  # at the drum, last step
    slipping: bool = False  # paying out because the tension is above the limit
    snagged: bool = False
    runaway: bool = False

    @property
    def power_w(self) -> float:
        """Mechanical power made now (T v)."""
        return self.tension_n * self.speed_m_s


def initial(length_m: float) -> WinchState:
    return WinchState(length_m=float(length_m))


def command(state: WinchState, params, action: str, length_m: float = 0.0,
            rate_m_s: float = math.nan) -> WinchState:
    """The winch told to do `action` (one of ACTIONS). relative_length reels by length_m
    (negative: in) at |rate_m_s| (max speed if NaN or 0); rate reels at rate_m_s (clipped to
    max speed). Raises ValueError naming the argument if it cannot be done."""
    if action not in ACTIONS:
        raise ValueError(f"winch action {action!r}; one of {', '.join(ACTIONS)}")
    top = params.max_speed_m_per_s
    if action == "relative_length":
        if not math.isfinite(length_m):
            raise ValueError(f"winch length {length_m!r} m: expected a finite number")
        target = state.length_m + length_m
        if not params.min_length_m <= target <= params.max_length_m:
            raise ValueError(f"winch target length {target:.1f} m is out of range "
                             f"[{params.min_length_m:g}, {params.max_length_m:g}] m")
        speed = abs(rate_m_s) if math.isfinite(rate_m_s) and rate_m_s != 0.0 else top
        return state._replace(action=action, target_length_m=target, rate_m_s=min(speed, top))
    if action == "rate":
        if not math.isfinite(rate_m_s):
            raise ValueError(f"winch rate {rate_m_s!r} m/s: expected a finite number")
        return state._replace(action=action, rate_m_s=max(-top, min(top, rate_m_s)),
                              target_length_m=math.nan)
    return state._replace(action=action, rate_m_s=0.0, target_length_m=math.nan)


def _wanted_speed(state: WinchState, params, tension_n: float) -> float:
    top, accel = params.max_speed_m_per_s, params.max_acceleration_m_per_s2
    if state.runaway:
        return top
    if state.action == "rate":
        return state.rate_m_s
    if state.action == "relaxed":
        return top if tension_n > 0.0 else 0.0
    if state.action == "relative_length":
        to_go = state.target_length_m - state.length_m
        stopping = math.sqrt(2.0 * accel * abs(to_go))  # the speed it can still stop from
        return math.copysign(min(state.rate_m_s, stopping), to_go)
    return 0.0


def _limit(wanted: float, state: WinchState, params, dt: float) -> float:
    dv = params.max_acceleration_m_per_s2 * dt
    speed = max(state.speed_m_s - dv, min(state.speed_m_s + dv, wanted))
    top = params.max_speed_m_per_s
    return max(-top, min(top, speed))


def step(state: WinchState, params, tension_n: float, dt: float) -> WinchState:
    """The winch after dt (s) with tension_n (N) at the drum during the step."""
    speed = _limit(_wanted_speed(state, params, tension_n), state, params, dt)
    slipping = tension_n > params.tension_limit_n and not state.runaway
    if slipping:  # the clutch slips at once: no motor's acceleration limit holds it
        slip = params.slip_gain_m_per_s_per_n * (tension_n - params.tension_limit_n)
        speed = max(speed, min(slip, params.max_speed_m_per_s))
    if state.snagged:
        speed = 0.0
    if (speed < 0.0 and state.length_m <= params.min_length_m) or (
            speed > 0.0 and state.length_m >= params.max_length_m):
        speed = 0.0  # at an end of the drum (a line that starts beyond one stays as it is)
    length = state.length_m + speed * dt
    if state.action == "relative_length" and not state.runaway and not slipping:
        before, target = state.length_m, state.target_length_m
        if before < target <= length or before > target >= length:  # crossed it this step
            length, speed = target, 0.0  # arrived: stop there (the ramp made it gentle)
    power = tension_n * speed
    electrical = electrical_power(power, params.efficiency)
    return WinchState(length, speed, state.action, state.target_length_m, state.rate_m_s,
                      state.energy_j + power * dt, state.electrical_energy_j + electrical * dt,
                      tension_n, slipping, state.snagged, state.runaway)


def electrical_power(power_w: float, efficiency: float) -> float:
    """At the generator's terminals: eta P made, P / eta taken when motoring (P < 0)."""
    return power_w * efficiency if power_w >= 0.0 else power_w / efficiency


def drum_tension(horizontal_n: float, vertical_n: float, length_m: float,
                 weight_n_per_m: float) -> float:
    """The tension at the anchor from H and V at the vehicle: the vertical part there is
    V - w l_t (zero where the line lies on the ground: the touchdown regime)."""
    return math.hypot(horizontal_n, max(vertical_n - weight_n_per_m * length_m, 0.0))


def advance(state: WinchState, params, outputs, weight_n_per_m: float, attached: bool,
            dt: float, snagged: bool = False, runaway: bool = False) -> WinchState:
    """The winch after one physics step whose model outputs (packing.OUT_*) are `outputs`;
    the tension at the drum is the catenary's at the anchor (none once the tether broke)."""
    if (snagged, runaway) != (state.snagged, state.runaway):
        state = state._replace(snagged=snagged, runaway=runaway)
    tension = drum_tension(outputs[OUT_TETHER_H], outputs[OUT_TETHER_V], state.length_m,
                           weight_n_per_m) if attached else 0.0
    return step(state, params, tension, dt)
