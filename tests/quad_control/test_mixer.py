"""Rotor allocation: exact inverse of the mixer inside the limits, priorities when saturated."""
# Tolerances: the mixer inverts a 4x4 allocation (condition number 300) and takes square roots,
# so what the rotors produce back is the demand to ~300 eps relative: rtol 1e-10 (and 1e-9 on a
# saturated demand, which is clipped and rescaled once more), atol 1e-15 N m for a moment of
# zero (1e-11 of the moment authority). Largest error seen over CPU kernels: 5e-4 of each.
import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_control.mixer import RotorMixer
from quad_model.vehicle import load_vehicle

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
MIXER = RotorMixer(PARAMS)
# A demand with a thrust near hover and small moments (well inside the limits).
MODERATE = (0.35, (1e-3, -5e-4, 1e-4))


def produced(speeds, params=PARAMS):
    """[u1, tau_x, tau_y, tau_z] the rotors make at these speeds."""
    return params.mixer @ (np.asarray(speeds) ** 2)


@pytest.mark.parametrize('layout', ['plus', 'x'])
def test_inside_the_limits_the_mixer_is_inverted_exactly(layout):
    params = dataclasses.replace(MEAM620, rotor_layout=layout)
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
    # The law's meaning at the boundary: some rotor sits at one of its limits.
    assert np.isclose(max(speeds), PARAMS.rotor_speed_max, rtol=1e-12) or min(speeds) == 0.0


def test_too_much_roll_keeps_the_moment_direction_and_uses_the_full_spread():
    thrust, tau = PARAMS.weight, (0.05, 0.02, 1e-4)
    speeds, saturated = MIXER.mix(thrust, tau)
    assert saturated
    u1, tau_x, tau_y, tau_z = produced(speeds)
    assert tau_x / tau_y == pytest.approx(tau[0] / tau[1], rel=1e-9)
    assert 0 < tau_x < tau[0]
    assert max(speeds) == pytest.approx(PARAMS.rotor_speed_max)
    assert min(speeds) == pytest.approx(PARAMS.rotor_speed_min, abs=1e-6)
    # tolerance: model (the law's bound on how far the collective moves)
    assert u1 == pytest.approx(thrust, rel=0.1), 'the collective moves only a little'


def test_zero_thrust_demand_still_gets_its_roll_moment():
    # An upside-down vehicle asks for no thrust; without roll authority it could not right itself.
    tau = (2e-3, 0.0, 0.0)
    speeds, saturated = MIXER.mix(0.0, tau)
    assert saturated
    u1, tau_x, tau_y, _ = produced(speeds)
    assert (tau_x, tau_y) == pytest.approx(tau[:2], abs=1e-12)
    assert 0.0 < u1 < PARAMS.weight
    assert min(speeds) == pytest.approx(PARAMS.rotor_speed_min, abs=1e-6)


def test_full_thrust_demand_gives_way_to_roll():
    tau = (2e-3, 0.0, 0.0)
    speeds, saturated = MIXER.mix(MIXER.max_thrust, tau)
    assert saturated
    u1, tau_x, _, _ = produced(speeds)
    assert tau_x == pytest.approx(tau[0])
    assert u1 < MIXER.max_thrust
    assert max(speeds) == pytest.approx(PARAMS.rotor_speed_max)


def test_thrust_beyond_the_rotors_is_clipped():
    speeds, saturated = MIXER.mix(10.0, (0.0, 0.0, 0.0))
    assert saturated
    np.testing.assert_allclose(speeds, PARAMS.rotor_speed_max)
    speeds, saturated = MIXER.mix(-1.0, (0.0, 0.0, 0.0))
    assert saturated
    np.testing.assert_allclose(speeds, PARAMS.rotor_speed_min)


@settings(max_examples=200, derandomize=True, deadline=None)
@given(thrust=st.floats(-1.0, 1.0), tau=st.tuples(*[st.floats(-0.05, 0.05)] * 3),
       layout=st.sampled_from(['plus', 'x']))
def test_limits_priorities_and_directions_hold_for_any_demand(thrust, tau, layout):
    params = dataclasses.replace(MEAM620, rotor_layout=layout)
    mixer = RotorMixer(params)
    speeds, saturated = mixer.mix(thrust, tau)
    speeds = np.asarray(speeds)
    assert np.all(speeds >= params.rotor_speed_min) and np.all(speeds <= params.rotor_speed_max)
    u1, *moments = produced(speeds, params)
    moments = np.asarray(moments)
    if not saturated:
        np.testing.assert_allclose(produced(speeds, params), [thrust, *tau], rtol=1e-8,
                                   atol=1e-12)
        return
    # Roll/pitch: same direction, never more than asked; yaw: same sign, never more.
    demanded = np.asarray(tau[:2])
    if np.linalg.norm(demanded) > 1e-12:
        cross = moments[0] * demanded[1] - moments[1] * demanded[0]
        assert abs(cross) <= 1e-9 * np.abs(demanded).max() * np.abs(moments[:2]).max() + 1e-18
        assert moments[:2] @ demanded >= -1e-15
        assert np.linalg.norm(moments[:2]) <= np.linalg.norm(demanded) * (1 + 1e-9) + 1e-15
    assert moments[2] * tau[2] >= -1e-18 and abs(moments[2]) <= abs(tau[2]) * (1 + 1e-9) + 1e-15
    assert mixer.min_thrust - 1e-12 <= u1 <= mixer.max_thrust + 1e-12
