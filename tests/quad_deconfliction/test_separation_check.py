"""The separation check on exact polynomials: closed-form closest approaches of straight lines,
the downwash stack, waits and hovers, and the proven bound against dense sampling."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_deconfliction.motion import Motion
from quad_deconfliction.separation_check import SeparationCheck, check_separation
from quad_model.polynomial import PiecewisePolynomial
from quad_model.separation import SeparationModel

MODEL = SeparationModel()
# The closest sample is within the check's tolerance of the proven lower bound, which is below
# the true minimum; rounding in the polynomial evaluation is ~1e-15 m against radii of 0.12 m.
TOLERANCE = SeparationCheck().tolerance + 1e-9


def line(start, end, duration, order=7):
    """A straight line at constant velocity as a `order` polynomial (one segment)."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    coefficients = np.zeros((1, 3, order + 1))
    coefficients[0, :, 0] = start
    coefficients[0, :, 1] = (end - start) / duration
    return PiecewisePolynomial(np.array([duration]), coefficients)


def closest_of_lines(a0, va, b0, vb, radii):
    """Closed form: min over t >= 0 of |(a0 - b0 + (va - vb) t) / r| and its time."""
    offset, rate = (np.asarray(a0) - b0) / radii, (np.asarray(va) - vb) / radii
    time = max(-offset @ rate / (rate @ rate), 0.0)
    return time, float(np.linalg.norm(offset + rate * time))


@pytest.mark.parametrize('height_offset, lateral', [(0.1, 0.0), (0.2, 0.05), (0.5, 0.3),
                                                    (0.0, 0.2)])
def test_two_crossing_lines_meet_their_closed_form_closest_approach(height_offset, lateral):
    duration = 4.0
    first = Motion.single(line([-2, 0, 1], [2, 0, 1], duration))
    second = Motion.single(line([lateral, -2, 1 + height_offset],
                                [lateral, 2, 1 + height_offset], duration))
    time, distance = closest_of_lines([-2, 0, 1], [1, 0, 0], [lateral, -2, 1 + height_offset],
                                      [0, 1, 0], MODEL.radii)
    report = check_separation([first, second], MODEL)
    assert report.lower_bound <= distance + 1e-12
    assert report.minimum == pytest.approx(distance, abs=TOLERANCE)
    assert report.minimum - report.lower_bound <= TOLERANCE
    assert report.separated == (distance >= 1.0)
    if distance < 1.0:
        assert report.conflicting_pairs == ((0, 1),)
        assert report.first_conflict.time <= time + 1e-9
        assert report.first_conflict.distance < 1.0
    else:
        assert report.first_conflict is None and report.conflicting_pairs == ()


def test_a_vertical_stack_inside_the_downwash_conflicts_and_beside_it_does_not():
    below = Motion.hover([0.0, 0.0, 1.0])
    above = Motion.hover([0.0, 0.0, 1.2])
    beside = Motion.hover([0.13, 0.0, 1.0])
    report = check_separation([below, above, beside], MODEL)
    assert report.conflicting_pairs == ((0, 1),)
    assert report.first_conflict.pair == (0, 1)
    assert report.first_conflict.distance == pytest.approx(0.2 / 0.3)
    alone = check_separation([below, beside], MODEL)
    assert alone.separated and alone.minimum == pytest.approx(0.13 / 0.12)


def test_a_vehicle_hovering_at_its_goal_is_met_by_a_later_one():
    """The first stops at the origin at t = 2 s and hovers; the second reaches it at 5 s."""
    first = Motion.single(line([-2, 0, 1], [0, 0, 1], 2.0))
    second = Motion.single(line([0, -3, 1], [0, 3, 1], 6.0), start_time=2.0)
    report = check_separation([first, second], MODEL)
    assert report.first_conflict is not None
    assert 4.8 < report.first_conflict.time < 5.0  # 0.12 m before the hover point: 0.12 s
    assert report.closest.time == pytest.approx(5.0, abs=1e-3)


def test_a_vehicle_waiting_at_its_start_is_met_before_it_begins():
    waiting = Motion.single(line([0, 0, 1], [3, 0, 1], 3.0), start_time=10.0)
    passing = Motion.single(line([-2, 0, 1.1], [2, 0, 1.1], 4.0))
    report = check_separation([waiting, passing], MODEL)
    assert not report.separated
    assert report.closest.time == pytest.approx(2.0, abs=1e-3)
    assert report.minimum == pytest.approx(0.1 / 0.3, abs=TOLERANCE)


def test_a_replan_switch_is_checked_from_its_switch_time():
    straight = Motion.single(line([-2, 0, 1], [2, 0, 1], 4.0))
    # From t = 1 s (at x = -1) it climbs out of the way instead.
    switched = straight.switched(1.0, line([-1, 0, 1], [-1, 0, 2], 1.0))
    crossing = Motion.single(line([0, -2, 1], [0, 2, 1], 4.0))
    assert not check_separation([straight, crossing], MODEL).separated
    assert check_separation([switched, crossing], MODEL).separated


def continuous(draw_values, segments) -> np.ndarray:
    """(segments, 3, 8) coefficients of unit-duration pieces, each starting where the one
    before ends: the check's speed bound covers motions without jumps, which min-snap's are."""
    coefficients = np.asarray(draw_values, float).reshape(segments, 3, 8)
    for piece in range(1, segments):
        coefficients[piece, :, 0] = coefficients[piece - 1].sum(axis=1)  # its value at tau = 1
    return coefficients


def random_motion(draw_values, segments):
    durations = np.full(segments, 1.0)
    return Motion.single(PiecewisePolynomial(durations, continuous(draw_values, segments)), 0.0)


coefficient = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.lists(coefficient, min_size=48, max_size=48),
       st.lists(coefficient, min_size=48, max_size=48),
       st.floats(-0.3, 0.3), st.floats(-0.6, 0.6))
def test_the_proven_bound_is_below_every_dense_sample(first, second, shift_x, shift_z):
    """Random continuous 7th-order curves of two segments, one shifted: the lower bound never
    exceeds a sample 1000 times denser than the check's grid, and the closest sample is one."""
    a = random_motion(first, 2)
    coefficients = continuous(second, 2)
    coefficients[:, 0, 0] += shift_x
    coefficients[:, 2, 0] += shift_z
    b = Motion.single(PiecewisePolynomial(np.full(2, 1.0), coefficients), 0.0)
    report = check_separation([a, b], MODEL)
    times = np.linspace(0.0, 2.0, 20_001)
    dense = MODEL.normalised_distance(a.positions(times) - b.positions(times))
    # Dense samples are exact evaluations: the bound is below each (float rounding ~1e-12).
    assert report.lower_bound <= dense.min() + 1e-9
    # The closest sample is within the tolerance of the true minimum, itself below every
    # dense sample (the check refines where it must, so it may find a closer one than they do).
    assert report.minimum <= dense.min() + TOLERANCE
    if report.lower_bound >= 1.0:
        assert dense.min() >= 1.0


def test_a_check_out_of_work_reports_the_pair_unresolved_as_a_conflict():
    # A pass 0.5 % outside the ellipsoid needs refinement near the closest approach; allowed to
    # refine only one interval a round, the check stops and counts the pair as conflicting,
    # never as separated: a bounded check errs on the safe side.
    passing = Motion.single(line([-2, 0, 1], [2, 0, 1], 4.0))
    grazing = Motion.hover([0.0, 0.12 * 1.005, 1.0])
    assert check_separation([passing, grazing], MODEL).separated
    stopped = check_separation([passing, grazing], MODEL,
                               check=SeparationCheck(max_open_intervals=1))
    assert not stopped.separated and stopped.conflicting_pairs == ((0, 1),)


def test_every_pair_of_a_swarm_is_checked_and_named():
    hovering = [Motion.hover([x, 0.0, 1.0]) for x in (0.0, 0.5, 1.0)]
    crossing = Motion.single(line([0.5, -1, 1.0], [0.5, 1, 1.0], 2.0))
    report = check_separation(hovering + [crossing], MODEL)
    assert report.conflicting_pairs == ((1, 3),)
    assert report.first_conflict.pair == (1, 3)
