"""A Crazyflie without a radio, for quad-cf --dry-run: cflib's own HighLevelCommander and
TrajectoryMemory run on it unchanged, so the packets and memory bytes it records are exactly
what cflib would send; a memory write past the 4096-byte memory fails as the firmware fails it.

The high-level packets are decoded back into the commands they carry (the layouts of
crtp_commander_high_level.c), for the dry run to print and for the tests to compare."""
from __future__ import annotations

import dataclasses
import struct

from quad_crazyflie.memory import TRAJECTORY_MEMORY_BYTES

# (name, struct layout after the command byte) of each high-level command cflib sends
HIGH_LEVEL_COMMANDS = {
    0: ('set_group_mask', '<B'),
    3: ('stop', '<B'),
    4: ('go_to', '<BBfffff'),
    5: ('start_trajectory', '<BBBBf'),
    6: ('define_trajectory', '<BBBIB'),
    7: ('takeoff', '<Bff?f'),
    8: ('land', '<Bff?f'),
    12: ('go_to', '<BBBfffff'),
    13: ('start_trajectory', '<BBBBBf'),
}
FIELDS = {
    ('stop', 1): ('group_mask',),
    ('set_group_mask', 1): ('group_mask',),
    ('go_to', 7): ('group_mask', 'relative', 'x', 'y', 'z', 'yaw', 'duration'),
    ('go_to', 8): ('group_mask', 'relative', 'linear', 'x', 'y', 'z', 'yaw', 'duration'),
    ('start_trajectory', 5): ('group_mask', 'relative', 'reversed', 'trajectory_id',
                              'timescale'),
    ('start_trajectory', 6): ('group_mask', 'relative', 'relative_yaw', 'reversed',
                              'trajectory_id', 'timescale'),
    ('define_trajectory', 5): ('trajectory_id', 'location', 'type', 'offset', 'pieces'),
    ('takeoff', 5): ('group_mask', 'height', 'yaw', 'use_current_yaw', 'duration'),
    ('land', 5): ('group_mask', 'height', 'yaw', 'use_current_yaw', 'duration'),
}


@dataclasses.dataclass(frozen=True)
class Command:
    """One recorded step: a decoded high-level packet, an arming or stop request, a memory
    write, or a wait; `at_s` [s] is the flight time it was sent."""

    name: str
    at_s: float
    fields: dict

    def describe(self) -> str:
        values = ', '.join(f'{key}={_short(value)}' for key, value in self.fields.items())
        return f'{self.at_s:7.2f} s  {self.name}({values})'


def _short(value):
    return f'{value:.4g}' if isinstance(value, float) else value


def decode_high_level(data: bytes) -> tuple:
    """(name, fields) of a high-level commander packet's payload."""
    name, layout = HIGH_LEVEL_COMMANDS[data[0]]
    values = struct.unpack(layout, bytes(data[1:]))
    return name, dict(zip(FIELDS[(name, len(values))], values))


class _Recorder:
    def __init__(self, crazyflie, name: str):
        self._crazyflie, self._name = crazyflie, name

    def send_arming_request(self, do_arm: bool):
        self._crazyflie.record('arm' if do_arm else 'disarm', {})

    def send_emergency_stop(self):
        self._crazyflie.record('emergency_stop', {})


class _Platform(_Recorder):
    def __init__(self, crazyflie, protocol_version: int):
        super().__init__(crazyflie, 'platform')
        self._protocol_version = protocol_version

    def get_protocol_version(self) -> int:
        return self._protocol_version


class _Memory:
    def __init__(self, trajectory_memory):
        self._trajectory_memory = trajectory_memory

    def get_mems(self, memory_type):
        from cflib.crazyflie.mem import MemoryElement
        return [self._trajectory_memory] if memory_type == MemoryElement.TYPE_TRAJ else []


class DryRunCrazyflie:
    """Enough of cflib's Crazyflie for quad_hardware.flight.fly, recording what it is sent.

    protocol_version  the CRTP protocol the pretended firmware speaks (10 and later: the
                      start_trajectory with relative yaw, 8 and later: go_to with linear)
    """

    def __init__(self, protocol_version: int = 10):
        from cflib.crazyflie.high_level_commander import HighLevelCommander
        from cflib.crazyflie.mem import MemoryElement, TrajectoryMemory
        self.commands: list = []
        self.memory = bytearray(TRAJECTORY_MEMORY_BYTES)
        self.time_s = 0.0
        self.high_level_commander = HighLevelCommander(self)
        self.platform = _Platform(self, protocol_version)
        self.supervisor = _Recorder(self, 'supervisor')
        self.localization = self.supervisor
        self.mem = _Memory(TrajectoryMemory(id=0, type=MemoryElement.TYPE_TRAJ,
                                            size=TRAJECTORY_MEMORY_BYTES, mem_handler=self))

    def record(self, name: str, fields: dict) -> None:
        self.commands.append(Command(name, self.time_s, fields))

    def wait(self, seconds: float) -> None:
        self.record('wait', {'seconds': float(seconds)})
        self.time_s += seconds

    # what cflib's HighLevelCommander calls
    def send_packet(self, packet) -> None:
        name, fields = decode_high_level(packet.data)
        self.record(name, fields)

    # what cflib's TrajectoryMemory calls (Memory.write)
    def write(self, memory, address: int, data, flush_queue: bool = False) -> None:
        end = address + len(data)
        if end > TRAJECTORY_MEMORY_BYTES:
            self.record('memory_write_failed', {'address': address, 'bytes': len(data)})
            memory.write_failed(memory, address)
            return
        self.memory[address:end] = data
        self.record('memory_write', {'address': address, 'bytes': len(data)})
        memory.write_done(memory, address)

    def named(self, *names) -> list:
        """The recorded commands of those names, in order."""
        return [command for command in self.commands if command.name in names]


# [s] the high-level commander's period on the vehicle (RATE_HL_COMMANDER, 100 Hz)
COMMANDER_PERIOD_S = 0.01


@dataclasses.dataclass(frozen=True)
class Replay:
    """Where the setpoints of a recorded flight go, on the firmware's commander
    (quad_crazyflie.commander) with a vehicle that tracks them exactly.

    duration_s      [s] from the first command to the end of the last wait
    highest_m       [m] the highest setpoint
    max_speed_mps   [m/s] the fastest setpoint velocity
    end_position    [m] the last setpoint position (None: never flew)
    landed          the commander ended idle (motors off) after a landing
    """

    duration_s: float
    highest_m: float
    max_speed_mps: float
    end_position: list
    landed: bool

    def describe(self) -> str:
        end = 'none' if self.end_position is None else ', '.join(
            f'{v:.3f}' for v in self.end_position)
        outcome = 'landed, motors off' if self.landed else 'NOT landed'
        return (f'replayed on the firmware\'s commander: {self.duration_s:.2f} s, highest '
                f'setpoint {self.highest_m:.3f} m, fastest {self.max_speed_mps:.3f} m/s, last '
                f'setpoint ({end}), {outcome}')


def _apply(commander, command: Command, memory: bytes, time_s: float) -> None:
    fields = command.fields
    if command.name == 'memory_write':
        commander.write_memory(fields['address'],
                               memory[fields['address']:fields['address'] + fields['bytes']])
    elif command.name == 'define_trajectory':
        commander.define_trajectory(fields['trajectory_id'], fields['offset'], fields['pieces'])
    elif command.name in ('takeoff', 'land'):
        yaw = None if fields['use_current_yaw'] else fields['yaw']
        getattr(commander, command.name)(fields['height'], fields['duration'], time_s, yaw,
                                         fields['group_mask'])
    elif command.name == 'go_to':
        commander.go_to([fields['x'], fields['y'], fields['z']], fields['yaw'],
                        fields['duration'], time_s, bool(fields['relative']),
                        bool(fields.get('linear', False)), fields['group_mask'])
    elif command.name == 'start_trajectory':
        commander.start_trajectory(fields['trajectory_id'], time_s, fields['timescale'],
                                   bool(fields['reversed']), bool(fields['relative']),
                                   bool(fields.get('relative_yaw', False)),
                                   fields['group_mask'])
    elif command.name in ('stop', 'emergency_stop'):
        commander.stop()


def replay(crazyflie: DryRunCrazyflie, start=(0.0, 0.0, 0.0), start_yaw: float = 0.0) -> Replay:
    """Run the recorded commands on the firmware's commander, stepping it every 10 ms from a
    vehicle on the ground at `start` that follows the setpoints exactly."""
    import numpy as np
    from quad_crazyflie.commander import EstimatedState, HighLevelCommander, PlannerState
    commander = HighLevelCommander()
    estimate = EstimatedState(np.asarray(start, dtype=float), np.zeros(3), start_yaw)
    highest, fastest, end, time_s = -np.inf, 0.0, None, 0.0
    last_motion, landed = None, False
    for command in crazyflie.commands:
        if command.name != 'wait':
            if command.name in ('stop', 'emergency_stop') and landed is False:
                # did the landing end (idle) before the motors were stopped?
                landed = last_motion == 'land' and commander.state is PlannerState.IDLE
            if command.name in ('takeoff', 'land', 'go_to', 'start_trajectory',
                                'emergency_stop'):
                last_motion, landed = command.name, False
            _apply(commander, command, bytes(crazyflie.memory), time_s)
            continue
        for t in np.arange(time_s, time_s + command.fields['seconds'], COMMANDER_PERIOD_S):
            setpoint = commander.step(float(t), estimate)
            if setpoint.point is None:
                continue
            point = setpoint.point
            estimate = EstimatedState(point.position.astype(float),
                                      point.velocity.astype(float), float(point.yaw))
            highest = max(highest, float(point.position[2]))
            fastest = max(fastest, float(np.linalg.norm(point.velocity)))
            end = [float(v) for v in point.position]
        time_s += command.fields['seconds']
    if last_motion == 'land' and commander.state is PlannerState.IDLE:
        landed = True
    return Replay(time_s, float(highest), fastest, end, bool(landed))
