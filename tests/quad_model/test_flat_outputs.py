"""FlatOutputs construction and the fast trajectory evaluator."""
# Tolerances: the evaluator and PiecewisePolynomial evaluate the same coefficients in another
# order (one power vector against Horner's scheme), both to ~10 eps of the terms summed, which are
# O(1) here: rtol and atol 1e-12. Largest error seen over CPU kernels: 2e-3 of it.
import dataclasses

import numpy as np
import pytest

from quad_model.flat_outputs import FlatOutputs, TrajectoryEvaluator
from quad_model.polynomial import PiecewisePolynomial


def random_trajectory(num_axes=4, order=7, seed=3):
    rng = np.random.default_rng(seed)
    return PiecewisePolynomial(rng.uniform(0.5, 2.0, size=3),
                               rng.normal(size=(3, num_axes, order + 1)))


@pytest.mark.parametrize('fraction', [0.0, 0.1, 0.35, 0.6, 0.99, 1.0])
def test_evaluator_matches_evaluate_derivatives(fraction):
    trajectory = random_trajectory()
    t = fraction * trajectory.duration
    expected = trajectory.evaluate_derivatives(t, 4)
    reference = TrajectoryEvaluator(trajectory).at(t)
    for d, name in enumerate(('position', 'velocity', 'acceleration', 'jerk', 'snap')):
        np.testing.assert_allclose(getattr(reference, name), expected[d, :3], rtol=1e-12,
                                   atol=1e-12, err_msg=name)
    assert reference.yaw == pytest.approx(expected[0, 3])
    assert reference.yaw_rate == pytest.approx(expected[1, 3])
    assert reference.yaw_acceleration == pytest.approx(expected[2, 3])
    # The unvalidated per-step construction gives what the validating one would.
    assert reference == FlatOutputs(**dataclasses.asdict(reference))
    assert all(isinstance(v, float) for v in reference.position + reference.snap)


def test_outside_the_trajectory_the_reference_is_at_rest():
    trajectory = random_trajectory()
    evaluator = TrajectoryEvaluator(trajectory)
    for t, at in ((-1.0, 0.0), (trajectory.duration + 0.5, trajectory.duration)):
        reference = evaluator.at(t)
        values = trajectory.evaluate(at)
        np.testing.assert_allclose(reference.position, values[:3])
        assert reference.yaw == pytest.approx(values[3])
        for name in ('velocity', 'acceleration', 'jerk', 'snap'):
            assert getattr(reference, name) == (0.0, 0.0, 0.0), name
        assert reference.yaw_rate == 0.0 and reference.yaw_acceleration == 0.0
    # At the very end the derivatives are the trajectory's own.
    np.testing.assert_allclose(evaluator.at(trajectory.duration).snap,
                               trajectory.evaluate(trajectory.duration, 4)[:3])


def test_breakpoints_belong_to_the_later_segment():
    trajectory = random_trajectory()
    evaluator = TrajectoryEvaluator(trajectory)
    breakpoints = trajectory.breakpoints
    assert evaluator.segment_of(breakpoints[1]) == 1
    assert evaluator.segment_of(breakpoints[-1]) == trajectory.num_segments - 1
    assert evaluator.segment_of(0.0) == 0


def test_low_order_and_three_axis_trajectories():
    trajectory = random_trajectory(num_axes=3, order=2)
    reference = FlatOutputs.from_polynomial(trajectory, 0.7)
    expected = trajectory.evaluate_derivatives(0.7, 4)
    np.testing.assert_allclose(reference.acceleration, expected[2, :3])
    assert reference.jerk == (0.0, 0.0, 0.0) and reference.snap == (0.0, 0.0, 0.0)
    assert reference.yaw == 0.0


def test_end_holds_the_final_point_with_zero_derivatives():
    trajectory = random_trajectory()
    end = TrajectoryEvaluator(trajectory).end()
    final = trajectory.evaluate(trajectory.duration)
    np.testing.assert_allclose(end.position, final[:3])
    assert end.yaw == pytest.approx(final[3])
    assert end.velocity == (0.0, 0.0, 0.0) and end.yaw_rate == 0.0


def test_hover_and_validation():
    hover = FlatOutputs.hover(np.array([1.0, 2.0, 3.0]), yaw=0.5)
    assert hover.position == (1.0, 2.0, 3.0) and hover.yaw == 0.5
    assert all(isinstance(v, float) for v in hover.position)
    with pytest.raises(ValueError, match='position'):
        FlatOutputs.hover([1.0, 2.0])
    with pytest.raises(ValueError, match='velocity'):
        FlatOutputs([0, 0, 0], velocity=[0, float('inf'), 0])
    with pytest.raises(ValueError, match='yaw_rate'):
        FlatOutputs([0, 0, 0], yaw_rate=float('nan'))
    with pytest.raises(ValueError, match='at least'):
        TrajectoryEvaluator(random_trajectory(num_axes=2))
