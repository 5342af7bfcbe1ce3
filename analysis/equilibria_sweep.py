"""Equilibrium sweeps over (beta, V_w, l_t), on local processes or a Dask cluster.

A task is one (beta, V_w) rotor balance with every tether length hung on it (the rotor loads do
not depend on the tether, see sitl/model/equilibrium.py), so a sweep costs
len(betas) x len(winds) balances whatever the number of tether lengths. Both engines run the
same pure task function and return the points in the same order, so their results are equal.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace

from sitl.model.equilibrium import Equilibrium, solve_equilibria
from sitl.model.params import VehicleParams


@dataclass(frozen=True)
class SweepSpec:
    """The grid: every beta x every wind x every tether length."""

    betas_deg: tuple
    winds_m_s: tuple
    tethers_m: tuple

    @property
    def n_points(self) -> int:
        return len(self.betas_deg) * len(self.winds_m_s) * len(self.tethers_m)

    def tasks(self, base: VehicleParams) -> list[tuple]:
        return [(_with_wind(base, wind), float(beta), tuple(float(t) for t in self.tethers_m))
                for wind in self.winds_m_s for beta in self.betas_deg]


def _with_wind(base: VehicleParams, wind: float) -> VehicleParams:
    return replace(base, environment=replace(base.environment, wind_speed_m_per_s=float(wind)))


def run_task(task: tuple) -> list[Equilibrium]:
    params, beta, tethers = task
    return solve_equilibria(params, beta, tethers)


def _ordered(results: dict, n: int) -> list[Equilibrium]:
    points = [e for k in range(n) for e in results[k]]
    return sorted(points, key=lambda e: (e.wind_m_s, e.tether_length_m, e.beta_deg))


def run_local(spec: SweepSpec, base: VehicleParams, workers: int = 2,
              progress: Callable[[int, int], None] | None = None) -> list[Equilibrium]:
    """The sweep on `workers` local processes (1: in this process)."""
    tasks = spec.tasks(base)
    results = {}
    if workers <= 1:
        for k, task in enumerate(tasks):
            results[k] = run_task(task)
            if progress:
                progress(k + 1, len(tasks))
        return _ordered(results, len(tasks))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_task, task): k for k, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), 1):
            results[futures[future]] = future.result()
            if progress:
                progress(done, len(tasks))
    return _ordered(results, len(tasks))


def run_dask(spec: SweepSpec, base: VehicleParams, address: str,
             progress: Callable[[int, int], None] | None = None,
             timeout_s: float = 30.0) -> list[Equilibrium]:
    """The sweep on the Dask distributed cluster whose scheduler listens at `address`."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise RuntimeError("--dask needs the 'cluster' extra: pip install "
                           "'autogyro-sitl[cluster]'") from None
    tasks = spec.tasks(base)
    results = {}
    with Client(address, timeout=timeout_s) as client:
        futures = client.map(run_task, tasks, pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        for done, future in enumerate(dask_completed(futures), 1):
            results[index[future.key]] = future.result()
            if progress:
                progress(done, len(tasks))
    return _ordered(results, len(tasks))
