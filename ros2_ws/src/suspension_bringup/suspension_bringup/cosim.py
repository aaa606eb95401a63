"""A co-simulation master for the exported FMUs (pure, no ROS): the plant FMU and the controller FMU connected
by fmpy, Gauss-Seidel at the plant's rate, the road from the project's road models.

Per communication step k (t_k = k h): the plant's outputs at t_k (states, the forces applied over the step
before) go to the controller's inputs, the controller steps (its command for [t_k, t_k+1] is then its
output), the command and the road at t_k and t_k+1 go to the plant's inputs, the plant steps. This is the
order of the in-process loop (``closedloop.run_closed_loop``), whose numbers the FMUs give (tested).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from halfcar_sim.fmi_plant import ROAD_INPUTS  # noqa: F401 (re-exported: the master's road inputs)
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from suspension_common.fmu_host import FmuInstance
from suspension_common.timegrid import step_period_ns
from suspension_common.vehicle import STATE_NAMES

from .closedloop import ThetaSeries

COMMANDS = ('u1', 'u2')
ESTIMATES = ('theta1_hat', 'theta2_hat')


@dataclass
class CosimResult(ThetaSeries):
    t: np.ndarray           # [s] t_k
    x: np.ndarray           # the plant FMU's states at t_k (n, 8)
    u: np.ndarray           # the controller FMU's commands for step k (n, 2) [N]
    theta: np.ndarray       # theta1_hat, theta2_hat after step k (n, 2)
    wall_time: float        # [s] of the stepping


def cosimulate(plant_fmu: str, controller_fmu: str, road: dict, duration: float, rate: float = 1000.0,
               plant_parameters: dict | None = None, controller_parameters: dict | None = None) -> CosimResult:
    """Run the two FMUs for ``duration`` [s] on the road ``road`` (a scenario's ``road:`` mapping)."""
    dt_ns = step_period_ns(rate)
    h = dt_ns * 1e-9
    n = int(round(duration * rate))
    sampler = RoadSampler(build_road(road), dt_ns)
    plant = FmuInstance(plant_fmu, {'rate': float(rate), **(plant_parameters or {})}, 'plant')
    ctrl = FmuInstance(controller_fmu, {'rate': float(rate), **(controller_parameters or {})}, 'controller')
    try:
        measure = plant.getter(STATE_NAMES + ('u1_applied', 'u2_applied'))
        give_state = ctrl.setter(STATE_NAMES + ('u1_applied', 'u2_applied'))
        command = ctrl.getter(COMMANDS + ESTIMATES)
        give_plant = plant.setter(COMMANDS + ROAD_INPUTS)
        X, U, TH = np.empty((n, 8)), np.empty((n, 2)), np.empty((n, 2))
        r0 = sampler.sample(0)[1:]
        t0 = time.perf_counter()
        for k in range(n):
            y = measure()
            X[k] = y[:8]
            give_state(y)
            ctrl.step(k * h, h)
            c = command()
            U[k], TH[k] = c[:2], c[2:]
            r1 = sampler.sample(k + 1)[1:]
            give_plant([c[0], c[1], *r0, *r1])
            plant.step(k * h, h)
            r0 = r1
        wall = time.perf_counter() - t0
    finally:
        plant.close()
        ctrl.close()
    return CosimResult(np.arange(n) * h, X, U, TH, wall)
