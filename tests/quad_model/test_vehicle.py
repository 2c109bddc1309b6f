"""VehicleParams: the presets, vehicle files, the description, rotor layouts and the mixer."""
# Tolerances: the mixer from the vehicle's constants against rotorpy's allocation written out, one
# or two products an entry: rel 1e-12. M^-1 M = I to the inverse's rounding, cond(M) * eps = 7e-14
# of the entries of size 1: abs 1e-9 leaves room for other layouts' larger arms.
import dataclasses

import numpy as np
import pytest

from quad_config.fields import ConfigError
from quad_config.paths import VEHICLES, config_dir, shipped_names
from quad_model.vehicle import DEFAULT_VEHICLE, VehicleParams, load_vehicle

MEAM620 = load_vehicle('meam620')


def test_the_presets_ship_and_meam620_is_the_default():
    assert {'meam620', 'crazyflie'} <= set(shipped_names(VEHICLES))
    assert DEFAULT_VEHICLE == 'meam620' and load_vehicle() == MEAM620
    assert load_vehicle(config_dir() / 'vehicles' / 'meam620.yaml') == MEAM620


def test_the_meam620_preset_is_the_seeds_flightsim_crazyflie():
    # MEAM 620 flightsim/crazyflie_params.py: mass, inertia, arm, k_thrust, k_drag, speeds.
    p = MEAM620
    assert (p.mass, p.inertia_xx, p.inertia_yy, p.inertia_zz) == (0.030, 1.43e-5, 1.43e-5,
                                                                  2.89e-5)
    assert (p.arm_length, p.thrust_coefficient, p.moment_coefficient) == (0.046, 2.3e-8, 7.8e-11)
    assert (p.rotor_speed_min, p.rotor_speed_max, p.rotor_layout) == (0.0, 2500.0, 'plus')
    assert p.motor_time_constant == 0 and not p.has_aerodynamics
    assert p.gravity == 9.81


def test_the_crazyflie_preset_holds_rotorpys_crazyflie():
    # Values of rotorpy 3.0.0 rotorpy/vehicles/crazyflie_params.py.
    params = load_vehicle('crazyflie')
    assert (params.mass, params.arm_length) == (0.03, 0.043)
    assert (params.thrust_coefficient, params.moment_coefficient) == (2.3e-08, 7.8e-10)
    assert params.motor_time_constant == 0.072 and params.rotor_layout == 'x'
    aerodynamics = (params.rotor_drag_coefficient, params.induced_inflow_coefficient)
    assert aerodynamics == (10.2506e-07, 7.553e-07)
    assert (params.frame_drag_coefficient_xy, params.frame_drag_coefficient_z) == (0.0, 0.0)
    d = 0.043 * 0.70710678118
    rotorpy_positions = [[d, d, 0], [d, -d, 0], [-d, -d, 0], [-d, d, 0]]  # r1..r4
    # tolerance: model (rotorpy's sqrt(1/2) carries 11 decimals: 0.043 * 6.5e-12 = 2.8e-13 apart)
    assert params.rotor_positions == pytest.approx(np.array(rotorpy_positions), abs=1e-12)
    assert params.rotor_directions.tolist() == [1, -1, 1, -1]
    # rotorpy's allocation f_to_TM (rows: thrust, cross(r, e_z)_x, cross(r, e_z)_y, k_m/k_eta
    # * direction), in thrust units; ours is in squared rotor speeds.
    cross = np.cross(params.rotor_positions, [0, 0, 1])
    f_to_tm = np.vstack([np.ones(4), cross[:, 0], cross[:, 1],
                         params.moment_coefficient / params.thrust_coefficient
                         * params.rotor_directions])
    assert params.mixer == pytest.approx(params.thrust_coefficient * f_to_tm, rel=1e-12)


def test_the_description_round_trips_exactly_and_names_what_differs():
    crazyflie = load_vehicle('crazyflie')
    for vehicle in (MEAM620, crazyflie):
        assert VehicleParams.from_description(vehicle.description) == vehicle
    assert MEAM620.differences(VehicleParams.from_description(MEAM620.description)) == []
    renamed = dataclasses.replace(MEAM620, name='elsewhere')
    assert MEAM620.differences(renamed) == [], 'the name is not a physical constant'
    differences = MEAM620.differences(crazyflie)
    assert 'arm_length: 0.046 vs 0.043' in differences
    assert 'rotor_layout: ' + repr('plus') + ' vs ' + repr('x') in differences
    assert not [d for d in differences if d.startswith(('mass', 'gravity', 'name'))]
    with pytest.raises(ConfigError, match='not valid YAML'):
        VehicleParams.from_description('mass: [')
    with pytest.raises(ConfigError, match='missing'):
        VehicleParams.from_description('mass: 0.03\n')


def test_plus_mixer_is_the_seed_equation_10():
    p = MEAM620
    kf, km, length = p.thrust_coefficient, p.moment_coefficient, p.arm_length
    seed = np.array([[kf, kf, kf, kf],
                     [0, kf * length, 0, -kf * length],
                     [-kf * length, 0, kf * length, 0],
                     [km, -km, km, -km]])
    assert np.array_equal(p.mixer, seed)
    assert p.mixer_inverse @ p.mixer == pytest.approx(np.eye(4), abs=1e-9)


def test_hover_speed_balances_the_weight():
    p = MEAM620
    assert 4 * p.thrust_coefficient * p.hover_rotor_speed ** 2 == pytest.approx(p.weight)


@pytest.mark.parametrize('change, match', [
    ({'mass': -1.0}, 'mass'),
    ({'rotor_layout': 'hex'}, 'rotor_layout'),
    ({'masss': 0.03}, 'unknown'),
    ({'rotor_speed_max': 500.0}, 'cannot lift'),
    ({'mass': 'fast'}, 'mass'),
    ({'mass': None}, 'missing mass'),
])
def test_bad_vehicle_files_name_the_file_and_the_field(tmp_path, change, match):
    import yaml
    fields = {k: v for k, v in dataclasses.asdict(MEAM620).items() if k != 'name'}
    fields.update(change)
    fields = {k: v for k, v in fields.items() if v is not None}
    path = tmp_path / 'vehicle.yaml'
    path.write_text(yaml.safe_dump(fields))
    with pytest.raises(ConfigError, match=match) as error:
        load_vehicle(str(path))
    assert str(error.value).startswith(f'vehicle: {path}')


def test_unknown_presets_list_the_shipped_ones():
    with pytest.raises(ConfigError, match="'falcon' is not a file and not a shipped vehicle "
                                          r'\(shipped: crazyflie, meam620'):
        load_vehicle('falcon')
