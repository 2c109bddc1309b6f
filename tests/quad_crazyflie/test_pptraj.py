"""The float32 evaluator (quad_crazyflie.pptraj) against the firmware's own pptraj.c, compiled
here (tests/quad_crazyflie/firmware.py; skips where the pinned copy or gcc is absent).

Tolerances. Positions, velocities, accelerations and jerks come from float32 +, * and / in the
same order on the same float32 inputs, each rounded once on both sides (the driver is built with
-ffp-contract=off): they must be bit-identical. The body rates and a turned trajectory go
through cosf/sinf, which glibc and numpy implement separately (each within 1 ulp of the true
value, not always the same float32), and a 1-ulp difference in cos(yaw) propagates through a
normalisation, two cross products and a dot product: a few ulps of the result, bounded here by
64 float32 epsilons of the vector's scale (relative 7.6e-6), far below any figure the firmware's
float32 arithmetic itself resolves."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_crazyflie.memory import Poly4dPieces
from quad_crazyflie.pptraj import (PiecewiseTrajectory, piecewise_eval,
                                   piecewise_eval_reversed, piecewise_positions)
from tests.quad_crazyflie.firmware import firmware_eval

F32_EPS = float(np.finfo(np.float32).eps)
TRIG_ULPS = 64


def random_pieces(seed: int, count: int, scale: float = 1.0) -> Poly4dPieces:
    rng = np.random.default_rng(seed)
    durations = rng.uniform(0.3, 2.5, count)
    coefficients = rng.normal(0.0, scale, (count, 4, 8)) / (1.0 + np.arange(8)) ** 2
    return Poly4dPieces(durations, coefficients)


def ours(trajectory, times, reversed_=False):
    evaluate = piecewise_eval_reversed if reversed_ else piecewise_eval
    rows = []
    for t in times:
        p = evaluate(trajectory, t)
        rows.append(np.concatenate([p.position, p.velocity, p.acceleration, p.jerk, p.omega,
                                    [p.yaw]]))
    return np.array(rows, dtype=np.float32)


def times_for(pieces, timescale, count=120, start=0.0):
    total = float(np.sum(pieces.durations)) * timescale
    # interior times, the piece boundaries exactly and the hold after the end
    inside = np.linspace(0.0, total, count)
    bounds = np.cumsum(pieces.durations.astype(np.float64)) * timescale
    return (start + np.concatenate([inside, bounds, [total + 1.0]])).astype(np.float32)


def assert_agrees(ours_rows, firmware_rows, turned: bool):
    exact = slice(0, 12) if not turned else slice(9, 12)  # jerk is never turned
    np.testing.assert_array_equal(ours_rows[:, exact], firmware_rows[:, exact])
    scale = np.maximum(np.abs(firmware_rows).max(axis=0), 1.0)
    assert np.all(np.abs(ours_rows - firmware_rows) <= TRIG_ULPS * F32_EPS * scale)


@pytest.mark.parametrize('seed, count, timescale', [(1, 1, 1.0), (2, 5, 1.0), (3, 31, 1.0),
                                                    (4, 7, 2.5), (5, 3, 0.4)])
def test_positions_and_derivatives_equal_pptraj_c_bit_for_bit(seed, count, timescale):
    pieces = random_pieces(seed, count)
    times = times_for(pieces, timescale, start=3.25)
    trajectory = PiecewiseTrajectory(pieces, np.float32(3.25), np.float32(timescale))
    firmware = firmware_eval(pieces.to_bytes(), times, start_time=3.25, timescale=timescale)
    assert_agrees(ours(trajectory, times), firmware, turned=False)


@pytest.mark.parametrize('reversed_', [False, True])
def test_shifted_turned_and_reversed_agree_with_pptraj_c(reversed_):
    pieces = random_pieces(11, 6)
    shift, shift_yaw, timescale = (0.5, -1.25, 0.75), 0.9, 1.5
    times = times_for(pieces, timescale)
    trajectory = PiecewiseTrajectory(pieces, np.float32(0.0), np.float32(timescale),
                                     np.array(shift, dtype=np.float32), np.float32(shift_yaw))
    firmware = firmware_eval(pieces.to_bytes(), times, timescale=timescale, shift=shift,
                             shift_yaw=shift_yaw, reversed_=reversed_)
    # reversed: pptraj.c shifts but never turns, so positions stay bit-identical there too
    assert_agrees(ours(trajectory, times, reversed_), firmware, turned=not reversed_)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), count=st.integers(1, 31),
       scale=st.sampled_from([1e-3, 1.0, 50.0]))
def test_vectorised_positions_equal_pptraj_c(seed, count, scale):
    pieces = random_pieces(seed, count, scale)
    times = times_for(pieces, 1.0, count=200)
    firmware = firmware_eval(pieces.to_bytes(), times)
    np.testing.assert_array_equal(piecewise_positions(pieces, times), firmware[:, :3])
