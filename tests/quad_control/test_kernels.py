"""The compiled law (quad_control.kernels) equals the Python reference (quad_control.controller)
on the pinned cases and on random states and references: both vehicle presets, both laws, every
term on (integral action over stateful steps, rotor-drag feed-forward, motor-lag lead), the
force limit and the mixer's saturation included; and the batch call equals one call per vehicle.

Tolerance, 1e-12 relative: the kernels repeat the reference operation for operation, in the same
order, so each intermediate differs at most by what LLVM may do differently from CPython, that
is fuse a multiply and an add (one rounding instead of two: half an ulp each) or call another
libm for sin, cos, sqrt and hypot (an ulp). The ~600 operations of a step chain a few such ulps
(2.2e-16 each) into every output, and the rotor speeds come through the mixer solve
w^2 = M^-1 [u1, tau], which multiplies a relative error by at most the condition number of M
(295 for the MEAM 620 vehicle, 33 for the Crazyflie): a few ulps times 295 is ~2e-13, inside
1e-12. A field that vanishes (a moment at hover) is compared absolutely against 1e-12 of the
field's natural scale (below). The rotor speeds are compared as squares: the mixer works on
w^2, whose rounding is ~1e-12 of the squared limit, and at a rotor's lower limit (0) the square
root magnifies it (w^2 = 1e-9 rad^2/s^2 is w = 3e-5 rad/s). Identical to the last bit on this
machine but at a rotor's limit, where LLVM's fused multiply-add of the yaw scaling rounds
differently.

At a saturation boundary (a desired force exactly at the tilt or thrust limit, a rotor exactly
at its speed limit) one rounding may put the two laws on different sides: there the test
compares which limit is active and the values off the boundary, a nanometre away on either
side, never the bit patterns of the decision.
"""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_control import kernels
from quad_control.config import ControllerGains
from quad_control.controller import ControlOutput, SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_model.vehicle import load_vehicle
from tests.fixtures.controller_cases import controller_for, stored_records
from tests.quad_control.references import crazyflie_vehicle_and_gains

STORED_CASES = stored_records()
RELATIVE = 1e-12
FLAGS = ('saturated', 'force_limited')
MEAM620 = load_vehicle('meam620')
CRAZYFLIE, CRAZYFLIE_GAINS = crazyflie_vehicle_and_gains()
PRESETS = {'meam620': (MEAM620, ControllerGains()), 'crazyflie': (CRAZYFLIE, CRAZYFLIE_GAINS)}
PERIOD_S = 0.002  # the node's 500 Hz


def natural_scales(params) -> dict:
    """The scale of each output field, for the absolute part of the tolerance: the maximum
    thrust, its moment about a rotor arm, the rotor speed limit, unit axes and rates, metres."""
    thrust = params.max_thrust
    arm = float(np.max(np.linalg.norm(params.rotor_positions, axis=1)))
    return {'thrust': thrust, 'moments': thrust * arm,
            'rotor_speeds_squared': params.rotor_speed_max ** 2,
            'desired_rotation': 1.0, 'desired_angular_velocity': 1.0,
            'desired_angular_acceleration': 1.0, 'position_error': 1.0, 'velocity_error': 1.0,
            'attitude_error': 1.0, 'angular_velocity_error': 1.0, 'disturbance_estimate': 1.0,
            'observed_disturbance': 1.0}


def assert_outputs_agree(compiled: ControlOutput, python: ControlOutput, params) -> None:
    """Every field within RELATIVE of the reference (flags equal)."""
    assert [getattr(compiled, f) for f in FLAGS] == [getattr(python, f) for f in FLAGS]
    for name, scale in natural_scales(params).items():
        if name == 'rotor_speeds_squared':
            ours, reference = (np.square(compiled.rotor_speeds),
                               np.square(python.rotor_speeds))
        else:
            ours, reference = np.ravel(getattr(compiled, name)), np.ravel(getattr(python, name))
        np.testing.assert_allclose(ours, reference, rtol=RELATIVE, atol=RELATIVE * scale,
                                   err_msg=name)


def pair(params, gains):
    return SE3Controller(params, gains), SE3Controller(params, gains, compiled=False)


def step_both(controllers, motion, reference, t):
    return [c.compute_motion(*motion, reference, t) for c in controllers]


def flags_of(output: ControlOutput) -> tuple:
    return tuple(getattr(output, f) for f in FLAGS)


def shifted(reference: FlatOutputs, delta: float) -> FlatOutputs:
    """The reference moved by `delta` [m] along each axis."""
    return dataclasses.replace(reference, position=tuple(p + delta for p in reference.position))


def assert_agree_or_at_a_boundary(params, gains, motion, reference, t, disturbance) -> None:
    """One step of each law from the same integral state: equal, or (flags differing) on a
    saturation boundary, where both agree a nanometre to either side of it."""
    controllers = pair(params, gains)
    for controller in controllers:
        controller.disturbance = disturbance
    compiled, python = step_both(controllers, motion, reference, t)
    if flags_of(compiled) == flags_of(python):
        assert_outputs_agree(compiled, python, params)
        return
    sides = set()
    for delta in (-1e-9, 1e-9):
        controllers = pair(params, gains)
        for controller in controllers:
            controller.disturbance = disturbance
        compiled, python = step_both(controllers, motion, shifted(reference, delta), None)
        assert_outputs_agree(compiled, python, params)
        sides.add(flags_of(python))
    assert len(sides) == 2, 'the laws disagree on a limit away from its boundary'


# -- the pinned cases ---------------------------------------------------------------------------

@pytest.mark.parametrize('index', range(len(STORED_CASES)))
def test_the_compiled_law_is_the_python_law_on_the_pinned_cases(index):
    case = STORED_CASES[index]
    controllers = controller_for(case, compiled=True), controller_for(case, compiled=False)
    motion = tuple(case[k] for k in ('position', 'velocity', 'orientation', 'angular_velocity'))
    compiled, python = step_both(controllers, motion, FlatOutputs(**case['reference']), None)
    assert_outputs_agree(compiled, python, controllers[1].params)


@pytest.mark.parametrize('index', range(0, len(STORED_CASES), 5))
def test_with_every_term_on_over_stateful_steps(index):
    """The shipped gains of the preset (drag, lead, integral on) over five steps at 500 Hz
    from a nonzero estimate: the integration, its anti-windup and the estimate agree."""
    case = STORED_CASES[index]
    params, gains = PRESETS[case['vehicle']]
    controllers = pair(params, dataclasses.replace(gains, law=case['law']))
    for controller in controllers:
        controller.disturbance = (0.2, -0.1, 0.3)
    motion = tuple(case[k] for k in ('position', 'velocity', 'orientation', 'angular_velocity'))
    reference = FlatOutputs(**case['reference'])
    for k in range(5):
        compiled, python = step_both(controllers, motion, reference, 1.0 + k * PERIOD_S)
        assert_outputs_agree(compiled, python, params)
    np.testing.assert_allclose(controllers[0].disturbance, controllers[1].disturbance,
                               rtol=RELATIVE, atol=RELATIVE)


def test_the_pinned_cases_integrate_and_saturate():
    """The stateful test above integrates somewhere and saturates somewhere (not vacuous)."""
    integrated = saturated = 0
    for case in STORED_CASES[::5]:
        params, gains = PRESETS[case['vehicle']]
        controller = SE3Controller(params, dataclasses.replace(gains, law=case['law']))
        motion = tuple(case[k] for k in ('position', 'velocity', 'orientation',
                                         'angular_velocity'))
        reference = FlatOutputs(**case['reference'])
        outputs = [controller.compute_motion(*motion, reference, 1.0 + k * PERIOD_S)
                   for k in range(5)]
        integrated += controller.disturbance != (0.0, 0.0, 0.0)
        saturated += any(o.saturated or o.force_limited for o in outputs)
    assert integrated >= 5 and saturated >= 5


@pytest.mark.parametrize('preset', sorted(PRESETS))
@pytest.mark.parametrize('rate_feedforward', (False, True))
def test_the_disturbance_observer_agrees_over_a_moving_flight(preset, rate_feedforward):
    """The observer on (rotor model, drag model, rate feed-forward on and off) over 40 steps of a
    state that moves and turns, with a gap that restarts it and a stateless step: its estimate,
    its internal state and every output agree."""
    params, gains = PRESETS[preset]
    gains = dataclasses.replace(gains, disturbance_observer=True,
                                disturbance_rate_feedforward=rate_feedforward)
    controllers = pair(params, gains)
    reference = FlatOutputs(position=(0.1, -0.2, 1.0), velocity=(1.0, 0.5, 0.0),
                            acceleration=(0.5, -0.3, 0.2), jerk=(1.0, 0.0, -1.0),
                            snap=(0.0, 2.0, 0.0), yaw=0.3, yaw_rate=0.2)
    t = 1.0
    for k in range(40):
        angle = 0.02 * k
        motion = ((0.01 * math.sin(k), 0.002 * k, 1.0), (1.0 + 0.1 * math.cos(k), 0.5, 0.05),
                  (math.sin(angle / 2) * 0.6, 0.0, math.sin(angle / 2) * 0.8,
                   math.cos(angle / 2)), (0.1, -0.2 * math.sin(k), 0.05))
        t += 0.5 if k == 20 else PERIOD_S  # a gap beyond MAX_INTEGRATION_STEP_S at step 20
        compiled, python = step_both(controllers, motion, reference, None if k == 30 else t)
        assert_outputs_agree(compiled, python, params)
    assert any(controllers[1].observed_disturbance)
    np.testing.assert_allclose(controllers[0].observed_disturbance,
                               controllers[1].observed_disturbance, rtol=RELATIVE, atol=RELATIVE)


# -- random states and references ---------------------------------------------------------------

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite)


@st.composite
def situations(draw):
    """(preset, law, state, reference, time, disturbance): near the reference, or far from it
    and in any attitude (force limit, mixer saturation, commanded free fall)."""
    preset = draw(st.sampled_from(sorted(PRESETS)))
    law = draw(st.sampled_from(('geometric', 'seed')))
    spread = draw(st.sampled_from((0.05, 1.0, 10.0)))
    quaternion = np.array(draw(st.tuples(finite, finite, finite, finite))) + (0, 0, 0, 1)
    quaternion = tuple(quaternion / np.linalg.norm(quaternion))
    reference = FlatOutputs(
        position=draw(vectors), velocity=tuple(3 * v for v in draw(vectors)),
        acceleration=tuple(8 * v for v in draw(vectors)),
        jerk=tuple(20 * v for v in draw(vectors)), snap=tuple(60 * v for v in draw(vectors)),
        yaw=math.pi * draw(finite), yaw_rate=2 * draw(finite), yaw_acceleration=5 * draw(finite))
    motion = (tuple(p + spread * v for p, v in zip(reference.position, draw(vectors))),
              tuple(v + 2 * spread * d for v, d in zip(reference.velocity, draw(vectors))),
              quaternion, tuple(5 * spread * v for v in draw(vectors)))
    limit = PRESETS[preset][1].integral_limit[0]
    disturbance = tuple(limit * v for v in draw(vectors))
    return preset, law, motion, reference, draw(st.sampled_from((None, 2.0))), disturbance


@settings(max_examples=300, deadline=None, derandomize=True)
@given(situations())
def test_the_compiled_law_is_the_python_law_on_random_cases(situation):
    preset, law, motion, reference, t, disturbance = situation
    params, gains = PRESETS[preset]
    assert_agree_or_at_a_boundary(params, dataclasses.replace(gains, law=law), motion,
                                  reference, t, disturbance)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(situations(), st.integers(2, 6))
def test_the_integral_state_agrees_over_random_step_sequences(situation, steps):
    preset, law, motion, reference, _, disturbance = situation
    params, gains = PRESETS[preset]
    controllers = pair(params, dataclasses.replace(gains, law=law))
    for controller in controllers:
        controller.disturbance = disturbance
    for k in range(steps):
        compiled, python = step_both(controllers, motion, reference, 3.0 + k * PERIOD_S)
        if flags_of(compiled) != flags_of(python):
            return  # a saturation boundary: the single-step test covers it
        assert_outputs_agree(compiled, python, params)


# -- at the boundaries --------------------------------------------------------------------------

def test_either_side_of_the_tilt_limit_the_laws_agree():
    """A horizontal error that asks for exactly the largest horizontal force, then a micrometre
    less and more: the same limit is active in both laws and the commands agree off the
    boundary."""
    gains = dataclasses.replace(ControllerGains(), integral=False)
    kp, g = gains.position_gain[0], MEAM620.gravity
    max_force = SE3Controller(MEAM620, gains).mixer.max_thrust / MEAM620.mass
    # f = (kp e, 0, g) is at the limit when kp e is the smaller of the tilt's and the thrust's.
    at_limit = min(g * math.tan(gains.max_tilt), math.sqrt(max_force ** 2 - g ** 2)) / kp
    active = []
    for error in (at_limit - 1e-6, at_limit + 1e-6):
        motion = ((-error, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
        compiled, python = step_both(pair(MEAM620, gains), motion,
                                     FlatOutputs.hover((0.0, 0.0, 0.0)), None)
        assert_outputs_agree(compiled, python, MEAM620)
        active.append(python.force_limited)
    assert active == [False, True]


# -- the batch ----------------------------------------------------------------------------------

def test_a_batch_call_equals_one_step_per_vehicle():
    """Twenty vehicles of both presets and laws in one `kernels.control` call, stateful: each
    row is what that vehicle's SE3Controller computes (same kernel: bit for bit)."""
    cases = STORED_CASES[:20]
    controllers = [SE3Controller(*PRESETS[c['vehicle']]) for c in cases]
    for index, case in enumerate(cases):
        params, gains = PRESETS[case['vehicle']]
        controllers[index] = SE3Controller(params, dataclasses.replace(gains, law=case['law']))
    count = len(cases)
    states = np.array([c['position'] + c['velocity'] + c['orientation'] + c['angular_velocity']
                       for c in cases])
    references = np.array([kernels.reference_row(FlatOutputs(**c['reference'])) for c in cases])
    parameters = np.array([c.parameter_row for c in controllers])
    integrators = kernels.new_integrators(count)
    outputs = np.zeros((count, kernels.OUTPUT_SIZE))
    for k in range(3):
        t = 1.0 + k * PERIOD_S
        kernels.control(states, references, parameters, integrators, np.full(count, t), outputs)
        for index, (case, controller) in enumerate(zip(cases, controllers)):
            single = controller.compute_motion(
                case['position'], case['velocity'], case['orientation'],
                case['angular_velocity'], FlatOutputs(**case['reference']), t)
            assert outputs[index].tolist() == kernels.output_row(single)
    assert integrators[:, :3].any(), 'no vehicle integrated: the test would not see it'


def test_the_layouts_are_consistent():
    assert kernels.OUTPUT_SIZE == len(kernels.output_row(
        SE3Controller(MEAM620).compute_motion((0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                              (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
                                              FlatOutputs.hover((0.0, 0.0, 0.0)))))
    assert len(kernels.reference_row(FlatOutputs.hover((0.0, 0.0, 0.0)))) == \
        kernels.REFERENCE_SIZE
    assert SE3Controller(MEAM620).parameter_row.shape == (kernels.PARAMETERS_SIZE,)
