"""quad-cf's flight through cflib, without hardware: against cflib's own packing (Poly4D,
TrajectoryMemory, HighLevelCommander on a recorder) and against the recorded sequence of
high-level calls of a fake Crazyflie, for both start_trajectory signatures."""
import struct

import numpy as np
import pytest

from quad_crazyflie.export import CrazyflieExport
from quad_crazyflie.memory import POLY4D_BYTES
from quad_hardware.dry_run import DryRunCrazyflie, decode_high_level, replay
from quad_hardware.flight import (FlightError, FlightPlan, fly, start_trajectory_style)
from quad_model.polynomial import PiecewisePolynomial


def export(count=3, seed=0) -> CrazyflieExport:
    rng = np.random.default_rng(seed)
    coefficients = rng.normal(0.0, 0.2, (count, 4, 8)) / (1.0 + np.arange(8)) ** 2
    return CrazyflieExport.of(PiecewisePolynomial(rng.uniform(0.5, 1.5, count), coefficients))


def plan_of(exported: CrazyflieExport, **options) -> FlightPlan:
    return FlightPlan(exported.pieces.segment_durations, exported.pieces.coefficients,
                      **options)


class Calls:
    """Records every call made on it, by name (a fake cflib service)."""

    def __init__(self, log: list, prefix: str):
        self._log, self._prefix = log, prefix

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self._log.append((f'{self._prefix}.{name}', args, kwargs))
        return call


class NewCommander(Calls):
    def start_trajectory(self, trajectory_id, time_scale=1.0, relative_position=False,
                         relative_yaw=False, reversed=False, group_mask=0):
        self._log.append(('hlc.start_trajectory', (trajectory_id,),
                          dict(time_scale=time_scale, relative_position=relative_position,
                               relative_yaw=relative_yaw, reversed=reversed)))


class OldCommander(Calls):
    def start_trajectory(self, trajectory_id, time_scale=1.0, relative=False, reversed=False,
                         group_mask=0):
        self._log.append(('hlc.start_trajectory', (trajectory_id,),
                          dict(time_scale=time_scale, relative=relative, reversed=reversed)))


class FakeMemory:
    def __init__(self, log):
        self._log, self.trajectory = log, []

    def write_data_sync(self, start_addr=0):
        data = b''.join(piece.pack() for piece in self.trajectory)
        self._log.append(('mem.write_data_sync', (start_addr, data), {}))
        return True


class FakeCrazyflie:
    def __init__(self, commander_class=NewCommander):
        self.log = []
        self.high_level_commander = commander_class(self.log, 'hlc')
        self.supervisor = Calls(self.log, 'supervisor')
        memory = FakeMemory(self.log)
        self.mem = type('Mem', (), {'get_mems': lambda _, kind: [memory]})()

    def names(self):
        return [name for name, _, _ in self.log]


def waits():
    seen = []
    return seen, seen.append


def test_the_sequence_of_high_level_calls():
    exported = export()
    crazyflie = FakeCrazyflie()
    seen, wait = waits()
    fly(crazyflie, plan_of(exported, trajectory_id=4, piece_offset=2, timescale=1.5), wait)
    assert crazyflie.names() == [
        'mem.write_data_sync', 'hlc.define_trajectory', 'supervisor.send_arming_request',
        'hlc.takeoff', 'hlc.start_trajectory', 'hlc.land', 'hlc.stop',
        'supervisor.send_arming_request']
    log = {name: (args, kwargs) for name, args, kwargs in crazyflie.log}
    start, data = log['mem.write_data_sync'][0]
    assert start == 2 * POLY4D_BYTES and data == exported.float32_pieces.to_bytes()
    assert log['hlc.define_trajectory'][0] == (4, 2 * POLY4D_BYTES, 3)
    assert log['hlc.takeoff'] == ((1.0, 2.0), {'yaw': None})
    assert log['hlc.start_trajectory'] == ((4,), dict(time_scale=1.5, relative_position=True,
                                                      relative_yaw=False, reversed=False))
    # each phase waits its own duration plus the settling second; the trajectory its
    # duration times the timescale
    assert seen[2] == pytest.approx(exported.pieces.duration * 1.5 + 1.0)


def test_cflib_before_0_1_29_gets_relative_and_refuses_relative_yaw():
    crazyflie = FakeCrazyflie(OldCommander)
    assert start_trajectory_style(crazyflie.high_level_commander) == 'relative'
    fly(crazyflie, plan_of(export(), reversed=True), waits()[1])
    started = [kwargs for name, _, kwargs in crazyflie.log if name == 'hlc.start_trajectory']
    assert started == [dict(time_scale=1.0, relative=True, reversed=True)]
    crazyflie = FakeCrazyflie(OldCommander)
    with pytest.raises(FlightError, match='relative yaw needs cflib 0.1.29'):
        fly(crazyflie, plan_of(export(), relative_yaw=True), waits()[1])
    assert crazyflie.log == []   # refused before the first packet


def test_the_installed_cflibs_signature_is_recognised():
    from cflib.crazyflie.high_level_commander import HighLevelCommander
    assert start_trajectory_style(HighLevelCommander(None)) in ('relative', 'relative_position')


def test_ctrl_c_in_flight_sends_the_emergency_stop():
    crazyflie = FakeCrazyflie()

    def wait(seconds):
        if crazyflie.names().count('hlc.start_trajectory'):
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        fly(crazyflie, plan_of(export()), wait)
    assert crazyflie.names()[-1] == 'supervisor.send_emergency_stop'
    assert 'hlc.land' not in crazyflie.names()


def test_an_absolute_trajectory_is_approached_at_its_first_point():
    exported = export()
    crazyflie = FakeCrazyflie()
    fly(crazyflie, plan_of(exported, relative=False, approach_duration_s=4.0), waits()[1])
    (args, _), = [(a, k) for name, a, k in crazyflie.log if name == 'hlc.go_to']
    first = exported.pieces.coefficients[0, :, 0]
    np.testing.assert_allclose(args, [*first, 4.0])


def test_cflibs_own_classes_send_the_poly4d_bytes_and_commands():
    from cflib.crazyflie.mem import Poly4D
    exported = export(5)
    crazyflie = DryRunCrazyflie()
    fly(crazyflie, plan_of(exported, piece_offset=1), crazyflie.wait)
    theirs = b''.join(Poly4D(float(d), *[Poly4D.Poly(list(map(float, a))) for a in p]).pack()
                      for d, p in zip(exported.pieces.segment_durations,
                                      exported.pieces.coefficients))
    assert bytes(crazyflie.memory[132:132 + 5 * 132]) == theirs == \
        exported.float32_pieces.to_bytes()
    (define,) = crazyflie.named('define_trajectory')
    assert define.fields == dict(trajectory_id=1, location=1, type=0, offset=132, pieces=5)
    (takeoff,) = crazyflie.named('takeoff')
    assert takeoff.fields['use_current_yaw'] is True and takeoff.fields['height'] == 1.0
    (start,) = crazyflie.named('start_trajectory')
    assert start.fields == dict(group_mask=0, relative=1, relative_yaw=0, reversed=0,
                                trajectory_id=1, timescale=1.0)


def test_the_recorded_flight_replays_on_the_firmwares_commander():
    exported = export(4)
    crazyflie = DryRunCrazyflie()
    fly(crazyflie, plan_of(exported, height_m=0.8), crazyflie.wait)
    result = replay(crazyflie)
    assert result.landed
    # relative: the trajectory starts at the hover point (0, 0, 0.8) and is shifted there
    first = exported.pieces.coefficients[0, :3, 0]
    last = exported.pieces.evaluate(exported.pieces.duration)[:3]
    expected_end = np.array([0.0, 0.0, 0.8]) + last - first
    np.testing.assert_allclose(result.end_position[:2], expected_end[:2], atol=1e-4)
    assert result.end_position[2] == pytest.approx(0.0, abs=1e-4)   # landed to 0 m


def test_plans_that_cannot_fly_are_refused_naming_why():
    for options, reason in [(dict(piece_offset=29), 'past the Crazyflie'),
                            (dict(trajectory_id=31), 'id 31'),
                            (dict(timescale=0.0), 'timescale'),
                            (dict(land_height_m=2.0), 'land_height_m'),
                            (dict(relative=False, relative_yaw=True), 'relative yaw')]:
        with pytest.raises(FlightError, match=reason):
            plan_of(export(), **options).check()
    with pytest.raises(FlightError, match='at most 31'):
        FlightPlan(np.ones(32), np.zeros((32, 4, 8))).check()


def test_decoding_matches_cflibs_struct_layouts():
    packet = struct.pack('<BBBBBBf', 13, 0, 1, 1, 0, 7, 2.0)
    assert decode_high_level(packet) == ('start_trajectory', dict(
        group_mask=0, relative=1, relative_yaw=1, reversed=0, trajectory_id=7, timescale=2.0))
    packet = struct.pack('<BBBBfffff', 12, 0, 1, 0, 1.0, 2.0, 3.0, 0.5, 4.0)
    name, fields = decode_high_level(packet)
    assert name == 'go_to' and fields['linear'] == 0 and fields['duration'] == 4.0
