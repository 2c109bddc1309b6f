"""Exports a real Crazyflie can fly: the uav_trajectories CSV read back by Crazyswarm2's own
reader, the raw upload as cflib packs it, the memory limits, and the float32 error figure
against the firmware's pptraj.c (compiled in tests/quad_crazyflie/firmware.py).

The float32 bound. Rounding the coefficients to float32 moves each by at most half an ulp
(relative 2^-24 = 6e-8), and each Horner step rounds once more: the position error is a few
float32 epsilons of sum_k |c_k| tau^k, about 1e-6 m for the metre-scale trajectories here; time
rounding adds |v| * ulp(t) / 2 (1e-7 s at 2 s). The tests compare with 64 epsilons of that
scale, which no correct evaluation exceeds and a wrong piece or a float64 evaluation would."""
import numpy as np
import pytest

from quad_crazyflie.export import (CrazyflieExport, PieceLimitError, csv_header, halved,
                                   read_poly4d, read_uav_csv, sample_times, write_uav_csv)
from quad_crazyflie.memory import (MAX_PIECES, POLY4D_BYTES, TRAJECTORY_MEMORY_BYTES,
                                   Poly4dPieces, TrajectoryMemoryError, check_definition)
from quad_model.polynomial import PiecewisePolynomial
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from tests.quad_crazyflie.firmware import firmware_eval, uav_trajectory

F32_EPS = float(np.finfo(np.float32).eps)


def built(waypoints, total_time=None) -> PiecewisePolynomial:
    config = TrajectoryConfig(total_time_s=total_time or 0.0, optimize_durations=False)
    return build_trajectory(waypoints, config).trajectory


TWO_WAYPOINTS = [[0.0, 0.0, 0.5], [1.0, 0.5, 1.0]]
SEVEN = [[0.4, 0.4, 1.0], [1.35, 0.65, 1.25], [2.75, 1.95, 2.45], [3.65, 2.65, 2.45],
         [4.25, 3.35, 2.45], [4.55, 3.55, 2.55], [4.6, 4.6, 2.5]]


def float32_bound(trajectory: PiecewisePolynomial) -> float:
    """[m] 64 float32 epsilons of the largest sum_k |c_k| T^k of a segment, plus the time
    rounding at the top speed."""
    durations = trajectory.segment_durations[:, None, None]
    powers = durations ** np.arange(trajectory.order + 1)
    scale = np.max(np.sum(np.abs(trajectory.coefficients[:, :3]) * powers, axis=2))
    speed = np.max(np.linalg.norm(trajectory.sample(0.01, 1)[1][:, :3], axis=1))
    return 64 * F32_EPS * (scale + speed * trajectory.duration)


def test_a_one_segment_trajectory_is_written_as_two_equal_halves(tmp_path):
    trajectory = built(TWO_WAYPOINTS)
    assert trajectory.num_segments == 1
    export = CrazyflieExport.of(trajectory)
    assert export.pieces.num_segments == 2
    np.testing.assert_allclose(export.pieces.segment_durations, [trajectory.duration / 2] * 2)
    times = np.linspace(0.0, trajectory.duration, 301)
    # the halves are the same polynomial, re-expanded in float64 (a few float64 ulps)
    np.testing.assert_allclose(export.pieces.evaluate(times)[:, :3], trajectory.evaluate(times),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(export.pieces.evaluate(times, 3)[:, :3],
                               trajectory.evaluate(times, 3),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize('waypoints', [TWO_WAYPOINTS, SEVEN], ids=['one-segment', 'six'])
def test_crazyswarm2_reads_the_csv_back_equal_to_the_trajectory(tmp_path, waypoints):
    module = uav_trajectory()
    trajectory = built(waypoints)
    report = write_uav_csv(tmp_path / 't.csv', trajectory)
    assert (tmp_path / 't.csv').read_text().splitlines()[0] == csv_header()
    theirs = module.Trajectory()
    theirs.loadcsv(str(tmp_path / 't.csv'))
    assert theirs.n_pieces() == report.pieces == max(2, trajectory.num_segments)
    assert theirs.duration == pytest.approx(trajectory.duration, rel=1e-15)
    for t in np.linspace(0.0, trajectory.duration, 97):
        # the CSV holds float64 repr()s: their evaluation equals ours to float64 rounding
        np.testing.assert_allclose(theirs.eval(t).pos, trajectory.evaluate(t)[:3],
                                   rtol=0, atol=1e-12)
    back = read_uav_csv(tmp_path / 't.csv')
    np.testing.assert_array_equal(back.coefficients, CrazyflieExport.of(trajectory)
                                  .pieces.coefficients)


def test_a_lower_order_or_yawless_trajectory_is_padded_to_four_axes_of_order_7():
    trajectory = PiecewisePolynomial([1.0, 2.0], np.arange(2 * 3 * 4, dtype=float)
                                     .reshape(2, 3, 4) / 10)
    export = CrazyflieExport.of(trajectory)
    assert export.pieces.coefficients.shape == (2, 4, 8)
    np.testing.assert_array_equal(export.pieces.coefficients[:, :3, :4],
                                  trajectory.coefficients)
    assert not np.any(export.pieces.coefficients[:, 3]) and not np.any(
        export.pieces.coefficients[:, :, 4:])


def test_the_raw_upload_is_cflibs_poly4d_packing(tmp_path):
    from cflib.crazyflie.mem import Poly4D
    trajectory = built(SEVEN)
    export = CrazyflieExport.of(trajectory)
    theirs = bytearray()
    for duration, coefficients in zip(export.pieces.segment_durations,
                                      export.pieces.coefficients):
        axes = [Poly4D.Poly(list(map(float, row))) for row in coefficients]
        theirs += Poly4D(float(duration), *axes).pack()
    assert export.float32_pieces.to_bytes() == bytes(theirs)
    export.write_poly4d(tmp_path / 't.poly4d')
    back = read_poly4d(tmp_path / 't.poly4d')
    np.testing.assert_array_equal(back.coefficients, export.float32_pieces.coefficients)
    assert len(theirs) == export.report().size_bytes == 6 * POLY4D_BYTES


def test_the_error_figure_is_the_firmwares_own(tmp_path):
    trajectory = built(SEVEN)
    export = CrazyflieExport.of(trajectory)
    report = export.report()
    times = sample_times(trajectory)
    firmware = firmware_eval(export.float32_pieces.to_bytes(), times.astype(np.float32))
    errors = np.linalg.norm(firmware[:, :3].astype(np.float64)
                            - trajectory.evaluate(times)[:, :3], axis=1)
    # the project's float32 evaluation is pptraj.c's bit for bit (test_pptraj.py), so the
    # largest error over the same times is the same number
    assert report.max_position_error_m == float(np.max(errors))
    assert report.samples == times.size
    assert 0.0 < report.max_position_error_m <= float32_bound(trajectory)


def test_the_report_counts_pieces_and_bytes_against_the_memory():
    report = CrazyflieExport.of(built(SEVEN)).report()
    assert (report.pieces, report.size_bytes) == (6, 6 * 132)
    assert (report.memory_bytes, report.max_pieces) == (TRAJECTORY_MEMORY_BYTES, 31)
    assert MAX_PIECES * POLY4D_BYTES <= TRAJECTORY_MEMORY_BYTES < (MAX_PIECES + 1) * POLY4D_BYTES


def pieces(count: int) -> PiecewisePolynomial:
    rng = np.random.default_rng(count)
    return PiecewisePolynomial(np.ones(count), rng.normal(size=(count, 4, 8)))


def test_31_pieces_fit_and_32_are_refused_with_the_reason():
    assert CrazyflieExport.of(pieces(31)).report().size_bytes == 4092
    with pytest.raises(PieceLimitError, match=r'32 pieces \(4224 bytes\).*4096-byte.*at most '
                                              r'31 pieces.*--max-pieces'):
        CrazyflieExport.of(pieces(32))


def test_definitions_past_the_memory_are_refused():
    check_definition(0, 0, 31)
    check_definition(30, 4096 - 132, 1)
    for args, reason in [((31, 0, 1), 'id 31'), ((0, 4096 - 131, 1), 'past'),
                         ((0, 0, 32), 'past'), ((0, 0, 0), '1..255')]:
        with pytest.raises(TrajectoryMemoryError, match=reason):
            check_definition(*args)


def test_bad_files_are_one_line_errors(tmp_path):
    (tmp_path / 'short.csv').write_text(csv_header() + '\n1.0,2.0\n')
    with pytest.raises(TrajectoryMemoryError, match='33 columns'):
        read_uav_csv(tmp_path / 'short.csv')
    (tmp_path / 'bad.poly4d').write_bytes(b'\0' * 131)
    with pytest.raises(TrajectoryMemoryError, match='131 bytes'):
        read_poly4d(tmp_path / 'bad.poly4d')
    with pytest.raises(TrajectoryMemoryError, match='> 0 s'):
        Poly4dPieces.from_bytes(b'\0' * 132)


def test_halving_keeps_every_derivative_continuous_at_the_midpoint():
    trajectory = pieces(1)
    two = halved(trajectory)
    middle = trajectory.duration / 2
    for derivative in range(8):
        np.testing.assert_allclose(two.evaluate(middle - 1e-12, derivative),
                                   two.evaluate(middle + 1e-12, derivative), atol=1e-8)


def test_csv_is_the_uav_trajectories_layout(tmp_path):
    original = pieces(3)
    write_uav_csv(tmp_path / 't.csv', original)
    lines = (tmp_path / 't.csv').read_text().splitlines()
    assert lines[0] == csv_header()
    assert lines[0].startswith('Duration,x^0,x^1,') and lines[0].endswith(',yaw^6,yaw^7')
    first = [float(v) for v in lines[1].split(',')]
    assert len(first) == 33 and first[0] == 1.0
    assert first[1:9] == original.coefficients[0, 0].tolist()    # x, lowest order first
    assert first[25:33] == original.coefficients[0, 3].tolist()  # yaw
    back = read_uav_csv(tmp_path / 't.csv')
    np.testing.assert_array_equal(back.coefficients, original.coefficients)  # repr: exact


def test_a_piece_beyond_order_7_is_refused(tmp_path):
    too_high = PiecewisePolynomial([1.0], np.ones((1, 4, 10)))
    with pytest.raises(TrajectoryMemoryError, match='order 7 at most'):
        write_uav_csv(tmp_path / 't.csv', too_high)


def test_the_csv_loads_as_a_2d_array_as_loadcsv_loads_it(tmp_path):
    # what loadcsv does first (Crazyswarm2 issue #746: a one-row file gives a 1-D array), so
    # that this holds without the pinned crazyflie_py too
    write_uav_csv(tmp_path / 't.csv', built(TWO_WAYPOINTS))
    data = np.loadtxt(tmp_path / 't.csv', delimiter=',', skiprows=1, usecols=range(33))
    assert data.shape == (2, 33) and data[:, 0].sum() > 0


def test_the_error_figure_is_within_the_float32_bound():
    for waypoints in (TWO_WAYPOINTS, SEVEN):
        trajectory = built(waypoints)
        report = CrazyflieExport.of(trajectory).report()
        assert 0.0 < report.max_position_error_m <= float32_bound(trajectory)
