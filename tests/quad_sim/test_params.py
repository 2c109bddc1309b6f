"""CrazyflieParams: defaults, vehicle files, rotor layouts and the mixer."""
import pathlib

import numpy as np
import pytest

from quad_common.config import ConfigError
from quad_sim.params import CrazyflieParams

VEHICLES = pathlib.Path(__file__).parents[2] / 'config' / 'vehicles'


def test_the_meam620_file_holds_exactly_the_defaults():
    assert CrazyflieParams.from_yaml(VEHICLES / 'crazyflie_meam620.yaml') == CrazyflieParams()


def test_the_rotorpy_file_holds_rotorpys_crazyflie():
    # Values of rotorpy 3.0.0 rotorpy/vehicles/crazyflie_params.py.
    params = CrazyflieParams.from_yaml(VEHICLES / 'crazyflie_rotorpy.yaml')
    assert (params.mass, params.arm_length) == (0.03, 0.043)
    assert (params.thrust_coefficient, params.moment_coefficient) == (2.3e-08, 7.8e-10)
    assert params.motor_time_constant == 0.072 and params.rotor_layout == 'x'
    d = 0.043 * 0.70710678118
    rotorpy_positions = [[d, d, 0], [d, -d, 0], [-d, -d, 0], [-d, d, 0]]  # r1..r4
    assert params.rotor_positions == pytest.approx(np.array(rotorpy_positions), abs=1e-12)
    assert params.rotor_directions.tolist() == [1, -1, 1, -1]
    # rotorpy's allocation f_to_TM (rows: thrust, cross(r, e_z)_x, cross(r, e_z)_y, k_m/k_eta
    # * direction), in thrust units; ours is in squared rotor speeds.
    cross = np.cross(params.rotor_positions, [0, 0, 1])
    f_to_tm = np.vstack([np.ones(4), cross[:, 0], cross[:, 1],
                         params.moment_coefficient / params.thrust_coefficient
                         * params.rotor_directions])
    assert params.mixer == pytest.approx(params.thrust_coefficient * f_to_tm, rel=1e-12)


def test_plus_mixer_is_the_seed_equation_10():
    p = CrazyflieParams()
    kf, km, length = p.thrust_coefficient, p.moment_coefficient, p.arm_length
    seed = np.array([[kf, kf, kf, kf],
                     [0, kf * length, 0, -kf * length],
                     [-kf * length, 0, kf * length, 0],
                     [km, -km, km, -km]])
    assert np.array_equal(p.mixer, seed)
    assert p.mixer_inverse @ p.mixer == pytest.approx(np.eye(4), abs=1e-9)


def test_hover_speed_balances_the_weight():
    p = CrazyflieParams()
    assert 4 * p.thrust_coefficient * p.hover_rotor_speed ** 2 == pytest.approx(p.weight)


@pytest.mark.parametrize('text, match', [
    ('mass: -1.0\n', 'mass'),
    ('rotor_layout: hex\n', 'rotor_layout'),
    ('masss: 0.03\n', 'unknown'),
    ('rotor_speed_max: 500.0\n', 'cannot lift'),
    ('mass: fast\n', 'mass'),
])
def test_bad_vehicle_files_name_the_field(tmp_path, text, match):
    path = tmp_path / 'vehicle.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        CrazyflieParams.from_yaml(path)
