"""Property tests (hypothesis, derandomized) of the simulator and the odometry conversions."""
# Tolerances: as in test_conversions.py, on the hypothesis states (values up to 1e3): 1e-9.
import numpy as np
from builtin_interfaces.msg import Time
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message

from quad_common.odometry import decode_odometry
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.conversions import odometry_from_state
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
finite = st.floats(-1e3, 1e3, allow_nan=False)
vectors = st.lists(finite, min_size=3, max_size=3)
quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda q: 0.6 < np.linalg.norm(q) < 1.4)
commands = st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=4, max_size=4)
PROPERTIES = settings(derandomize=True, max_examples=60, deadline=None)


@PROPERTIES
@given(vectors, vectors, quaternions, vectors)
def test_odometry_round_trip(position, velocity, orientation, angular_velocity):
    state = VehicleState(position, velocity, np.array(orientation) / np.linalg.norm(orientation),
                         angular_velocity)
    back = decode_odometry(serialize_message(odometry_from_state(state, Time())))
    for name in ('position', 'velocity', 'orientation', 'angular_velocity'):
        assert np.allclose(getattr(back, name), getattr(state, name), atol=1e-9)


@PROPERTIES
@given(st.lists(commands, min_size=1, max_size=20), quaternions, st.booleans())
def test_any_command_keeps_a_unit_quaternion_and_speeds_in_limits(
        sequence, orientation, motor_lag):
    import dataclasses
    params = dataclasses.replace(PARAMS, motor_time_constant=0.02)
    sim = QuadrotorSimulator(params, SimulatorConfig(motor_lag=motor_lag),
                             initial_state=VehicleState(position=[0, 0, 100],
                                                        orientation=orientation))
    for command in sequence:
        result = sim.step(command, 0.004)
        state = sim.state
        assert abs(np.linalg.norm(state.orientation) - 1.0) < 1e-12
        assert np.all(state.rotor_speeds >= params.rotor_speed_min)
        assert np.all(state.rotor_speeds <= params.rotor_speed_max)
        expected_clip = any(c < params.rotor_speed_min or c > params.rotor_speed_max
                            for c in command)
        assert result.clipped == expected_clip
        assert state.position[2] >= 0.0  # the floor at z = 0 holds
