"""The issue's realistic flights: rotorpy's Crazyflie (motor lag, rotor drag) in a 2 m/s wind
with 0.5 m/s Dryden turbulence, on every shipped world, the whole graph in one process. Each
reaches its goal with a clearance of at least the arm length and a tracking RMS (against the
ground truth) of at most 2 cm, the issue's bounds; the measured figures are in docs/realism.md."""
import pytest

from quad_bringup.mission.flight import EXIT_OK, run_flight
from quad_bringup.mission.mission import build_mission, write_parameters
from quad_model.vehicle import load_vehicle
from tests.graph.flights import report_of

pytestmark = [pytest.mark.ros, pytest.mark.graph]

WORLDS = ('default', 'maze', 'forest', 'window')
WIND = dict(vehicle='crazyflie', wind_speed=(2.0, 0.0, 0.0), turbulence=0.5)


@pytest.mark.parametrize('world', WORLDS)
def test_the_crazyflie_flies_every_world_in_wind_and_turbulence(world, tmp_path):
    mission = build_mission(world_file=world, out_dir=tmp_path, in_process=True, **WIND)
    code = run_flight(mission, write_parameters(mission))
    report = report_of(tmp_path)
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed']
    assert report['environment'] == {'wind_speed': [2.0, 0.0, 0.0], 'turbulence': 0.5}
    assert report['min_clearance_m'] >= load_vehicle('crazyflie').arm_length
    assert report['tracking_error_rms_m'] <= 0.02
    print(f"{world}: RMS {report['tracking_error_rms_m'] * 1e3:.2f} mm, max "
          f"{report['tracking_error_max_m'] * 1e3:.2f} mm, clearance "
          f"{report['min_clearance_m'] * 1e3:.1f} mm")


def test_the_crazyflie_holds_the_track_in_strong_turbulence(tmp_path):
    """Issue 22: Dryden gusts of sigma 1.5 m/s on the default world, the disturbance observer
    on (the crazyflie preset's gains). Bound: the issue's 8 mm RMS for gusts at 1 m/s; without
    the observer this flight measures ~11 mm (docs/realism.md), so the bound sees it."""
    mission = build_mission(world_file='default', out_dir=tmp_path, in_process=True,
                            vehicle='crazyflie', turbulence=1.5)
    code = run_flight(mission, write_parameters(mission))
    report = report_of(tmp_path)
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed']
    assert report['min_clearance_m'] >= load_vehicle('crazyflie').arm_length
    assert report['tracking_error_rms_m'] <= 0.008
    print(f"default, sigma 1.5 m/s: RMS {report['tracking_error_rms_m'] * 1e3:.2f} mm, max "
          f"{report['tracking_error_max_m'] * 1e3:.2f} mm")
