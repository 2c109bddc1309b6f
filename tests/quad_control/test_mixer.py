"""Rotor allocation: exact inverse of the mixer inside the limits, priorities when saturated."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_control.mixer import RotorMixer
from quad_sim.params import CrazyflieParams

PARAMS = CrazyflieParams()
MIXER = RotorMixer(PARAMS)
# A demand with a thrust near hover and small moments (well inside the limits).
MODERATE = (0.35, (1e-3, -5e-4, 1e-4))


def produced(speeds, params=PARAMS):
    """[u1, tau_x, tau_y, tau_z] the rotors make at these speeds."""
    return params.mixer @ (np.asarray(speeds) ** 2)


@pytest.mark.parametrize('layout', ['plus', 'x'])
def test_inside_the_limits_the_mixer_is_inverted_exactly(layout):
    params = CrazyflieParams(rotor_layout=layout)
    speeds, saturated = RotorMixer(params).mix(*MODERATE)
    assert not saturated
    np.testing.assert_allclose(produced(speeds, params), [MODERATE[0], *MODERATE[1]],
                               rtol=1e-10, atol=1e-15)


def test_hover_thrust_gives_the_hover_speed_on_every_rotor():
    speeds, saturated = MIXER.mix(PARAMS.weight, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(speeds, PARAMS.hover_rotor_speed, rtol=1e-12)
    assert not saturated


def test_too_much_yaw_is_dropped_before_roll_and_pitch():
    thrust, tau_xy = PARAMS.weight, (2e-3, 1e-3)
    speeds, saturated = MIXER.mix(thrust, (*tau_xy, 5e-2))
    assert saturated
    u1, tau_x, tau_y, tau_z = produced(speeds)
    assert u1 == pytest.approx(thrust, rel=1e-9)
    assert (tau_x, tau_y) == pytest.approx(tau_xy, rel=1e-9)
    assert 0 < tau_z < 5e-2
    assert max(speeds) == pytest.approx(PARAMS.rotor_speed_max) or min(speeds) == 0.0


def test_too_much_roll_keeps_thrust_and_the_moment_direction():
    thrust, tau = PARAMS.weight, (0.05, 0.02, 1e-4)
    speeds, saturated = MIXER.mix(thrust, tau)
    assert saturated
    u1, tau_x, tau_y, tau_z = produced(speeds)
    assert u1 == pytest.approx(thrust, rel=1e-9)
    assert tau_x / tau_y == pytest.approx(tau[0] / tau[1], rel=1e-9)
    assert 0 < tau_x < tau[0]
    # Yaw gets only the room left over; here a rotor is at a limit, so it got less than asked.
    assert 0 <= tau_z < tau[2]
    assert np.isclose(max(speeds), PARAMS.rotor_speed_max) or np.isclose(min(speeds), 0.0)


def test_thrust_beyond_the_rotors_is_clipped():
    speeds, saturated = MIXER.mix(10.0, (0.0, 0.0, 0.0))
    assert saturated
    np.testing.assert_allclose(speeds, PARAMS.rotor_speed_max)
    speeds, saturated = MIXER.mix(-1.0, (1e-3, 0.0, 0.0))
    assert saturated
    np.testing.assert_allclose(speeds, PARAMS.rotor_speed_min)


@settings(max_examples=200, derandomize=True, deadline=None)
@given(thrust=st.floats(-1.0, 1.0), tau=st.tuples(*[st.floats(-0.05, 0.05)] * 3),
       layout=st.sampled_from(['plus', 'x']))
def test_speeds_always_within_limits_and_thrust_kept_when_possible(thrust, tau, layout):
    params = CrazyflieParams(rotor_layout=layout)
    mixer = RotorMixer(params)
    speeds, saturated = mixer.mix(thrust, tau)
    speeds = np.asarray(speeds)
    assert np.all(speeds >= params.rotor_speed_min) and np.all(speeds <= params.rotor_speed_max)
    achievable = min(max(thrust, mixer.min_thrust), mixer.max_thrust)
    assert produced(speeds, params)[0] == pytest.approx(achievable, rel=1e-9, abs=1e-12)
    if not saturated:
        np.testing.assert_allclose(produced(speeds, params)[1:], tau, rtol=1e-8, atol=1e-12)
