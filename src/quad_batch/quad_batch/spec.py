"""A batch spec: the factors whose product is the batch, checked before anything runs (no Ray,
no rclpy).

    factors:
      world: [default, forest, worlds/my_city.json]   # shipped names or files
      vehicle: [meam620, crazyflie]                   # presets or vehicle files
      wind_speed: [[0, 0, 0], [2, 0, 0]]              # [m/s] quad-fly --wind-speed
      turbulence: [0.0, 0.5]                          # [m/s] quad-fly --turbulence
      seed: [1, 2, 3]                                 # quad-fly --seed
      params: [gains_a.yaml]                          # quad-fly --params
      options: ["", "--odom-noise mocap"]             # any other quad-fly options
    exclude: [{vehicle: meam620, turbulence: 0.5}]
    include: [{world: maze, seed: 7}]
    timeout_s: 300                                    # [s] wall time of one mission

Files are relative to the spec's folder. An `exclude` entry drops every mission whose factors
match all its keys; an `include` entry adds one mission (its factors; those it leaves out take
quad-fly's defaults). A factor left out of `factors` takes quad-fly's default. Each mission is
checked as quad-fly checks its own command line (quad_bringup.mission.fly), so a world that does
not load or an option quad-fly refuses is refused here, naming the entry.
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import pathlib
import shlex
import typing

from quad_bringup.mission.fly import mission_of, parse_arguments
from quad_bringup.mission.mission import MissionError
from quad_common.cli import UsageError
from quad_config.fields import ConfigError
from quad_config.files import read_yaml

FACTORS = ('world', 'vehicle', 'wind_speed', 'turbulence', 'seed', 'params', 'options')
"""The factors a spec may vary, in the table's column order."""
SPEC_KEYS = ('factors', 'exclude', 'include', 'timeout_s')
DEFAULT_TIMEOUT_S = 300.0
# quad-fly options the batch sets itself, or that make a mission wait for a person.
RESERVED_OPTIONS = {
    '--out': 'the batch gives each mission its own folder',
    '--in-process': 'the batch always flies in-process',
    '--world': 'use the world factor', '--vehicle': 'use the vehicle factor',
    '--wind-speed': 'use the wind_speed factor', '--turbulence': 'use the turbulence factor',
    '--seed': 'use the seed factor', '--params': 'use the params factor',
    '--wait-for-goal': 'a batch mission cannot wait for a person',
    '--foxglove': 'a batch mission has no live view',
}
MISSION_ID_LENGTH = 12  # hex digits of the SHA-256 of the factors: 48 bits


class SpecError(ValueError):
    """The spec cannot be run as written; the message names the entry."""


@dataclasses.dataclass(frozen=True)
class MissionSpec:
    """One mission of the batch: its factor values (as written in the spec) and its quad-fly
    options (files resolved against the spec's folder)."""

    factors: typing.Mapping[str, typing.Any]
    argv: typing.Tuple[str, ...]

    @property
    def mission_id(self) -> str:
        """A stable hash of the factor values: the same spec gives the same ids, in any order
        and on any machine."""
        text = json.dumps({k: self.factors[k] for k in sorted(self.factors)}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:MISSION_ID_LENGTH]


@dataclasses.dataclass(frozen=True)
class BatchSpec:
    path: pathlib.Path
    missions: typing.Tuple[MissionSpec, ...]
    timeout_s: float
    """[s] wall time of one mission (then its process group is killed)"""
    factor_names: typing.Tuple[str, ...]
    """the factors the spec varies, in FACTORS order"""


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f'{what}: expected a finite number, got {value!r}')
    return float(value)


def _text(value, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise SpecError(f'{what}: expected a name or a file, got {value!r}')
    return value


def _file_or_name(value: str, folder: pathlib.Path) -> str:
    """A value that names a file (a path separator or a file suffix) resolved against the spec's
    folder; a bare name (a shipped world or vehicle preset) as it is."""
    looks_like_file = '/' in value or pathlib.PurePath(value).suffix != ''
    return str((folder / value).resolve()) if looks_like_file else value


def _level_argv(factor: str, value, folder: pathlib.Path, what: str) -> list:
    """The quad-fly options of one factor value (SpecError for a bad value)."""
    if factor == 'world':
        return ['--world', _file_or_name(_text(value, what), folder)]
    if factor == 'vehicle':
        return ['--vehicle', _file_or_name(_text(value, what), folder)]
    if factor == 'params':
        return ['--params', str((folder / _text(value, what)).resolve())]
    if factor == 'wind_speed':
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise SpecError(f'{what}: expected [vx, vy, vz] in m/s, got {value!r}')
        return ['--wind-speed', *(repr(_number(v, what)) for v in value)]
    if factor == 'turbulence':
        return ['--turbulence', repr(_number(value, what))]
    if factor == 'seed':
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise SpecError(f'{what}: expected an integer >= 0, got {value!r}')
        return ['--seed', str(value)]
    if not isinstance(value, str):
        raise SpecError(f'{what}: expected a string of quad-fly options, got {value!r}')
    try:
        words = shlex.split(value)
    except ValueError as error:
        raise SpecError(f'{what}: {error}') from None
    for word in words:
        option = word.split('=', 1)[0]
        if option in RESERVED_OPTIONS:
            raise SpecError(f'{what}: {option} is not allowed here: {RESERVED_OPTIONS[option]}')
    return words


def _levels(factors, folder: pathlib.Path) -> dict:
    """factor -> list of (value, argv); SpecError naming the entry."""
    if not isinstance(factors, dict) or not factors:
        raise SpecError('factors: expected a mapping of factor names to lists of values')
    unknown = [name for name in factors if name not in FACTORS]
    if unknown:
        raise SpecError(f'factors: unknown factor {unknown[0]!r}; the factors are '
                        f'{", ".join(FACTORS)}')
    levels = {}
    for name in FACTORS:
        if name not in factors:
            continue
        values = factors[name]
        if not isinstance(values, list) or not values:
            raise SpecError(f'factors.{name}: expected a non-empty list, got {values!r}')
        seen = set()
        levels[name] = []
        for index, value in enumerate(values):
            what = f'factors.{name}[{index}]'
            argv = _level_argv(name, value, folder, what)
            key = json.dumps(value, sort_keys=True)
            if key in seen:
                raise SpecError(f'{what}: {value!r} is listed twice')
            seen.add(key)
            levels[name].append((value, argv))
    return levels


def _partial(entry, where: str, folder: pathlib.Path) -> dict:
    """An exclude/include entry: a mapping of known factors to values."""
    if not isinstance(entry, dict) or not entry:
        raise SpecError(f'{where}: expected a mapping of factors to values, got {entry!r}')
    for name, value in entry.items():
        if name not in FACTORS:
            raise SpecError(f'{where}: unknown factor {name!r}; the factors are '
                            f'{", ".join(FACTORS)}')
        _level_argv(name, value, folder, f'{where}.{name}')
    return entry


def _entries(data: dict, key: str, folder: pathlib.Path) -> list:
    entries = data.get(key, [])
    if not isinstance(entries, list):
        raise SpecError(f'{key}: expected a list of mappings, got {entries!r}')
    return [_partial(entry, f'{key}[{i}]', folder) for i, entry in enumerate(entries)]


def _matches(factors: dict, entry: dict) -> bool:
    return all(name in factors and json.dumps(factors[name], sort_keys=True)
               == json.dumps(value, sort_keys=True) for name, value in entry.items())


def _mission(pairs) -> MissionSpec:
    factors = {name: value for name, value, _ in pairs}
    argv = [word for _, _, words in pairs for word in words]
    return MissionSpec(factors, tuple(argv))


def _check_mission(mission: MissionSpec, where: str) -> None:
    """Refuse what quad-fly would refuse (a world that does not load, a bad option...)."""
    try:
        mission_of(parse_arguments([*mission.argv, '--in-process', '--out',
                                    '/nonexistent/quad-batch-check']))
    except (UsageError, MissionError) as error:
        raise SpecError(f'{where}: {" ".join(str(error).split())}') from None


def _timeout(data: dict) -> float:
    value = data.get('timeout_s', DEFAULT_TIMEOUT_S)
    timeout = _number(value, 'timeout_s')
    if timeout <= 0:
        raise SpecError(f'timeout_s: must be > 0, got {value!r}')
    return timeout


def spec_from_mapping(data, path: pathlib.Path) -> BatchSpec:
    """The checked BatchSpec of a parsed spec document (`path`: where it was read)."""
    if not isinstance(data, dict):
        raise SpecError(f'{path}: expected a mapping with {", ".join(SPEC_KEYS)}')
    unknown = [key for key in data if key not in SPEC_KEYS]
    if unknown:
        raise SpecError(f'unknown key {unknown[0]!r}; a spec has {", ".join(SPEC_KEYS)}')
    folder = path.parent
    levels = _levels(data.get('factors'), folder)
    exclude = _entries(data, 'exclude', folder)
    include = _entries(data, 'include', folder)
    names = tuple(levels)
    product = [_mission(combination) for combination in itertools.product(
        *([(name, value, argv) for value, argv in levels[name]] for name in names))]
    missions = [m for m in product if not any(_matches(m.factors, e) for e in exclude)]
    for index, entry in enumerate(include):
        pairs = [(name, entry[name], _level_argv(name, entry[name], folder, 'include'))
                 for name in FACTORS if name in entry]
        missions.append(_mission(pairs))
    unique = {}
    for mission in missions:
        unique.setdefault(mission.mission_id, mission)
    if not unique:
        raise SpecError('the exclude list leaves no mission')
    for mission in unique.values():
        _check_mission(mission, f'mission {describe(mission.factors)}')
    all_names = tuple(n for n in FACTORS if n in names or any(n in e for e in include))
    return BatchSpec(path, tuple(unique.values()), _timeout(data), all_names)


def load_spec(path) -> BatchSpec:
    """The checked BatchSpec of a YAML file; SpecError (one line) naming what is wrong."""
    path = pathlib.Path(path)
    try:
        data = read_yaml(path)
    except ConfigError as error:
        raise SpecError(str(error).replace('\n', ' ')) from None
    try:
        return spec_from_mapping(data, path.resolve())
    except SpecError as error:
        named = str(path) in str(error) or str(path.resolve()) in str(error)
        raise SpecError(str(error) if named else f'{path}: {error}') from None


def describe(factors: typing.Mapping) -> str:
    """One short line for a mission's factors, e.g. 'world=default seed=2'."""
    return ' '.join(f'{k}={json.dumps(v)}' for k, v in factors.items()) or '(all defaults)'
