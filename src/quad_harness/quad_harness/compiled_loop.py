"""quad_harness.closed_loop's flight with the whole loop compiled: reference, control law and
physics of every period in one numba call (no rclpy).

`fly_compiled(simulator, controller, evaluator, duration, rate, winds)` is `fly` for a reference
that is a TrajectoryEvaluator and a compiled SE3Controller: the same periods in the same order
(the reference at the simulator's time, the controller's stateful step, the command clipped and
held over the period's RK4 sub-steps, the flight stopped at a crash), from the same kernels
(quad_control.kernels, quad_sim.dynamics) on the simulator's and the controller's own state,
which are left where `fly` leaves them. Only the reference's polynomial is evaluated by a loop
here instead of numpy's matrix product: the two round differently in the last bits
(tests/integration/test_compiled_loop.py). Why: in Python a period costs the interpreter
~20 us around ~2 us of compiled arithmetic (benchmarks/closed_loop.py); batches of flights and
soak tests want the arithmetic alone.
"""
from __future__ import annotations


import numba
import numpy as np

from quad_harness.closed_loop import FlightLog, flight_periods
import quad_control.kernels as kernels
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import TrajectoryEvaluator
import quad_sim.dynamics as dynamics
from quad_sim.simulator import QuadrotorSimulator


def fly_compiled(simulator: QuadrotorSimulator, controller: SE3Controller,
                 evaluator: TrajectoryEvaluator, duration: float,
                 control_rate_hz: float = 500.0, winds=None) -> FlightLog:
    """`fly(simulator, controller, evaluator.at, duration, control_rate_hz)` in one compiled
    call; `winds` (n, 3) [m/s] the wind of each period (None: calm)."""
    period, steps = flight_periods(duration, control_rate_hz)
    winds = np.zeros((steps, 3)) if winds is None else np.ascontiguousarray(winds, float)
    if winds.shape != (steps, 3) or not np.all(np.isfinite(winds)):
        raise ValueError(f'winds must be ({steps}, 3) finite numbers [m/s], got shape '
                         f'{winds.shape}')
    arguments, (low, high) = simulator.compiled_step_arguments(period)
    matrices, breakpoints, start, end = evaluator.tables()
    log = (np.zeros(steps), np.zeros((steps, 3)), np.zeros((steps, 3)), np.zeros((steps, 4)),
           np.zeros((steps, 4)), np.zeros(steps, dtype=np.bool_), np.zeros(steps, dtype=np.bool_))
    done, contact, block, on_ground, substeps = _fly(
        *arguments, low, high, controller.parameter_row, controller.integrator_row, matrices,
        breakpoints, start, end, evaluator.duration, simulator.time_ns,
        round(period * 1e9), steps, winds, *log)
    simulator.account_steps(done, period, contact, block, on_ground, substeps)
    times, positions, desired, orientations, commands, saturated, limited = (
        entry[:done] for entry in log)
    return FlightLog(times, positions, desired, orientations, commands, saturated, limited,
                     contact != dynamics.FREE)


@numba.njit(cache=True)
def _reference(matrices, breakpoints, start, end, duration, t, values):
    """TrajectoryEvaluator.at(t) into `values` (its 20-value layout)."""
    if t < 0.0:
        values[:] = start
        return
    if t > duration:
        values[:] = end
        return
    last = matrices.shape[0] - 1
    index = min(max(np.searchsorted(breakpoints, t, side='right') - 1, 0), last)
    tau = t - breakpoints[index]
    matrix = matrices[index]
    for row in range(matrix.shape[0]):
        total, power = 0.0, 1.0
        for k in range(matrix.shape[1]):
            total += matrix[row, k] * power
            power *= tau
        values[row] = total


@numba.njit(cache=True)
def _fly(body, rotors, model, options, bounds, blocks, substeps, h, low, high, parameters,
         integrator, matrices, breakpoints, start, end, duration, time_ns, period_ns, steps,
         winds, times, positions, desired, orientations, commands, saturated, limited):
    """The periods of `fly_compiled`: (periods done, contact code, block, on the ground,
    sub-steps done in the last period)."""
    values = np.zeros(20)
    on_ground = False
    for k in range(steps):
        t = (time_ns + k * period_ns) * 1e-9
        _reference(matrices, breakpoints, start, end, duration, t, values)
        v = values
        result = kernels._law(
            (body[0], body[1], body[2]), (body[3], body[4], body[5]),
            (body[6], body[7], body[8], body[9]), (body[10], body[11], body[12]),
            (v[0], v[1], v[2]), (v[4], v[5], v[6]), (v[8], v[9], v[10]), (v[12], v[13], v[14]),
            (v[16], v[17], v[18]), v[3], v[7], v[11], parameters, integrator, t)
        speeds = result[2]
        times[k] = t
        for i in range(3):
            positions[k, i] = body[i]
            desired[k, i] = v[i]
        for i in range(4):
            orientations[k, i] = body[6 + i]
            commands[k, i] = speeds[i]
        saturated[k], limited[k] = result[3], result[4]
        command = (min(max(speeds[0], low), high), min(max(speeds[1], low), high),
                   min(max(speeds[2], low), high), min(max(speeds[3], low), high))
        done, contact, block, on_ground = dynamics.advance(
            body, rotors, command, model, options, bounds, blocks, substeps, h, winds[k])
        if contact != dynamics.FREE:
            return k + 1, contact, block, on_ground, done
    return steps, dynamics.FREE, -1, on_ground, substeps
