"""The Dryden wind (MIL-HDBK-1797 filters: variance, correlation time, seeding) and the odometry
noise and latency, without ROS; and how the loop applies both."""
# Tolerances: the Dryden filters are discretised exactly (matrix exponentials of 2x2 systems and
# a Lyapunov solve, condition below 1e3): the stationary covariance is kept to 1e-12 and sigma^2
# to rel 1e-9. The sampled statistics below are marked 'tolerance: statistical': their bounds
# are a few standard errors of the seeded draws.
import math

import numpy as np
import pytest

from quad_config.fields import ConfigError
from quad_sim.config import SimNodeConfig, build_loop
from quad_sim.sensors import MOCAP_DENSITIES, OdometryNoiseConfig, OdometrySensor
from quad_sim.wind import Wind, WindConfig, _discretise, dryden_filters, dryden_scales

PERIOD = 0.002


def test_the_handbook_scales_at_low_altitude():
    # h = 10 ft (the model's floor; 2 m is below it): L_w = h / 2, L_u = 2 L_v = h / 0.1852^1.2.
    (lu, lv, lw), (su, sv, sw) = dryden_scales(2.0, 1.0)
    h = 10 * 0.3048
    assert lw == pytest.approx(h / 2) and lu == pytest.approx(2 * lv)
    assert lu == pytest.approx(h / (0.177 + 0.00823) ** 1.2)
    assert (su, sv) == (1.0, 1.0) and sw == pytest.approx((0.177 + 0.00823) ** 0.4)
    assert dryden_scales(1000.0, 1.0)[0][2] == pytest.approx(1000 * 0.3048 / 2)  # clamped


@pytest.mark.parametrize('airspeed', [1.0, 5.0])
def test_each_filter_has_the_variance_sigma_squared_at_any_period(airspeed):
    sigmas = dryden_scales(2.0, 0.7)[1]
    for (numerator, denominator), sigma in zip(dryden_filters(2.0, 0.7, airspeed), sigmas):
        for period in (PERIOD, 0.05):
            transition, factor, output, stationary = _discretise(numerator, denominator, period)
            assert output @ stationary @ output == pytest.approx(sigma ** 2, rel=1e-9)
            # Discretised exactly: the stationary covariance is kept from period to period.
            np.testing.assert_allclose(transition @ stationary @ transition.T + factor @ factor.T,
                                       stationary, atol=1e-12)


def test_the_gusts_have_the_set_mean_spread_and_correlation_and_repeat_with_the_seed():
    config = WindConfig(wind_speed=(2.0, 0.0, 0.0), turbulence=0.5, seed=3)
    wind = Wind(config, PERIOD, np.random.default_rng(3))
    samples = np.array([wind.advance() for _ in range(300_000)])  # 600 s
    (lu, _, _), (su, sv, sw) = dryden_scales(2.0, 0.5)
    # 600 s hold ~50 correlation times L_u / V of u: the spread is within ~20 %.
    # tolerance: statistical (the seeded draws are the same on every machine)
    np.testing.assert_allclose(samples.std(axis=0), (su, sv, sw), rtol=0.2)
    # tolerance: statistical
    np.testing.assert_allclose(samples.mean(axis=0), (2.0, 0.0, 0.0), atol=0.25)
    # u is first order with the time constant L_u / V: correlation exp(-1) after it.
    lag = round(lu / 2.0 / PERIOD)
    u = samples[:, 0] - samples[:, 0].mean()
    correlation = np.mean(u[:-lag] * u[lag:]) / np.var(u)
    # tolerance: statistical
    assert correlation == pytest.approx(math.exp(-1), abs=0.15)
    again = Wind(config, PERIOD, np.random.default_rng(3))
    assert [again.advance() for _ in range(5)] == [tuple(v) for v in samples[:5]]


def test_without_turbulence_the_wind_is_the_mean_and_bad_settings_are_refused():
    wind = Wind(WindConfig(wind_speed=(1.0, -2.0, 0.5)), PERIOD, np.random.default_rng(0))
    assert wind.advance() == (1.0, -2.0, 0.5)
    for bad in (dict(wind_speed=(1.0, 2.0)), dict(turbulence=-1.0),
                dict(wind_speed=(math.nan, 0.0, 0.0)), dict(seed=-1)):
        with pytest.raises(ConfigError):
            WindConfig(**bad)


BODY = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0, 0.01, 0.02, 0.03]


def test_odometry_noise_has_the_density_times_root_half_the_rate():
    sensor = OdometrySensor(OdometryNoiseConfig(**MOCAP_DENSITIES), 500.0,
                            np.random.default_rng(1))
    measured = np.array([sensor.measure(BODY) for _ in range(20_000)])
    scale = math.sqrt(250.0)
    # Unit quaternions: a norm of 4 terms, to a few eps.
    np.testing.assert_allclose(np.linalg.norm(measured[:, 6:10], axis=1), 1.0, atol=1e-12)

    spread = measured.std(axis=0)
    # tolerance: statistical, for the spreads and the mean below (20,000 seeded draws: a spread
    # is known to 1 / sqrt(2 * 20,000) = 0.5 %, the 5 % bounds are 10 of those)
    np.testing.assert_allclose(spread[0:3], 5e-4 * scale, rtol=0.05)
    np.testing.assert_allclose(spread[3:6], 5e-3 * scale, rtol=0.05)
    np.testing.assert_allclose(spread[10:13], 5e-4 * scale, rtol=0.05)
    # A small rotation vector theta about body x: q_x ~ theta / 2.
    np.testing.assert_allclose(spread[6:9], 5e-4 * scale / 2, rtol=0.05)
    np.testing.assert_allclose(measured.mean(axis=0), BODY, atol=2e-3)


def test_latency_delivers_the_state_of_that_many_periods_earlier():
    sensor = OdometrySensor(OdometryNoiseConfig(latency_periods=2), 500.0,
                            np.random.default_rng(1))
    states = [[float(i)] * 13 for i in range(5)]
    delivered = [sensor.measure(s)[0] for s in states]
    assert delivered == [0.0, 0.0, 0.0, 1.0, 2.0]
    sensor.reset()
    assert sensor.measure(states[4])[0] == 4.0
    exact = OdometrySensor(OdometryNoiseConfig(), 500.0, np.random.default_rng(1))
    assert exact.measure(BODY) is BODY


def test_the_loop_applies_the_wind_and_the_same_seed_flies_the_same():
    config = SimNodeConfig(initial_position=(0.0, 0.0, 1.0), vehicle='crazyflie')
    windy = WindConfig(wind_speed=(2.0, 0.0, 0.0), turbulence=0.5, seed=7)

    def fly(wind):
        loop = build_loop(config, wind, OdometryNoiseConfig(position_noise_density=1e-4))
        hover = loop.held_command
        for _ in range(250):
            loop.advance(hover)
        return loop.simulator.rigid_body, loop.wind_speed, loop.measured_rigid_body(
            loop.simulator.rigid_body)

    calm_body, calm_wind, _ = fly(WindConfig())
    body, wind, measured = fly(windy)
    assert calm_wind == (0.0, 0.0, 0.0) and wind != (2.0, 0.0, 0.0)
    assert body[3] > calm_body[3] + 0.05, 'pushed downwind within 0.5 s'
    assert fly(windy) == (body, wind, measured)
    assert measured != body and abs(measured[0] - body[0]) < 0.01
