"""The batch spec: the product of the factors, exclude and include, stable mission ids, quad-fly
options per factor, and every bad spec refused before anything runs, with one line and exit 2."""
import json
import pathlib

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quad_batch import cli
from quad_batch.spec import FACTORS, SpecError, load_spec, spec_from_mapping

ROOT = pathlib.Path(__file__).resolve().parents[2]


def write_spec(folder: pathlib.Path, data) -> pathlib.Path:
    path = folder / 'spec.yaml'
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def refusal(tmp_path, capsys, data) -> str:
    """The one line quad-batch prints for a refused spec (exit 2, nothing run or written)."""
    out = tmp_path / 'out'
    assert cli.main([str(write_spec(tmp_path, data)), '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('quad-batch: '), err
    assert 'Traceback' not in err
    assert not out.exists()
    return err


def test_the_product_less_exclude_plus_include(tmp_path):
    spec = load_spec(write_spec(tmp_path, {
        'factors': {'vehicle': ['meam620', 'crazyflie'], 'seed': [1, 2, 3],
                    'turbulence': [0.0, 0.5]},
        'exclude': [{'vehicle': 'meam620', 'turbulence': 0.5}],
        'include': [{'world': 'maze', 'seed': 7}],
        'timeout_s': 60}))
    assert len(spec.missions) == 2 * 3 * 2 - 3 + 1
    assert spec.timeout_s == 60.0
    assert spec.factor_names == ('world', 'vehicle', 'turbulence', 'seed')
    assert not any(m.factors.get('vehicle') == 'meam620' and m.factors.get('turbulence') == 0.5
                   for m in spec.missions)
    included = spec.missions[-1]
    assert included.factors == {'world': 'maze', 'seed': 7}
    assert included.argv == ('--world', 'maze', '--seed', '7')
    assert len({m.mission_id for m in spec.missions}) == len(spec.missions)


def test_factors_become_quad_fly_options_with_files_relative_to_the_spec(tmp_path):
    (tmp_path / 'worlds').mkdir()
    world = json.loads((ROOT / 'config/worlds/default.json').read_text())
    (tmp_path / 'worlds/mine.json').write_text(json.dumps(world))
    (tmp_path / 'gains.yaml').write_text('quad_control:\n  ros__parameters:\n    kp_position: '
                                         '[6.0, 6.0, 8.0]\n')
    spec = load_spec(write_spec(tmp_path, {'factors': {
        'world': ['worlds/mine.json'], 'wind_speed': [[1, 0, 0]], 'params': ['gains.yaml'],
        'options': ['--odom-noise mocap']}}))
    mission, = spec.missions
    assert mission.argv == ('--world', str(tmp_path / 'worlds/mine.json'), '--wind-speed',
                            '1.0', '0.0', '0.0', '--params', str(tmp_path / 'gains.yaml'),
                            '--odom-noise', 'mocap')


def test_mission_ids_are_a_hash_of_the_factor_values_only(tmp_path):
    first = load_spec(write_spec(tmp_path, {'factors': {'seed': [1, 2], 'vehicle': ['meam620']}}))
    other = tmp_path / 'elsewhere'
    other.mkdir()
    second = load_spec(write_spec(other, {'factors': {'vehicle': ['meam620'], 'seed': [2, 1]},
                                          'timeout_s': 9}))
    assert ({m.mission_id: m.factors for m in first.missions}
            == {m.mission_id: m.factors for m in second.missions})


@pytest.mark.parametrize('data, named', [
    ({'factors': {'control': ['position']}}, "unknown factor 'control'"),
    ({'factors': {'swarm': ['swap']}}, "unknown factor 'swarm'"),
    ({'factors': {'seed': [1]}, 'repeat': 3}, "unknown key 'repeat'"),
    ({'factors': {'world': ['nowhere.json']}}, 'nowhere.json'),
    ({'factors': {'world': ['atlantis']}}, 'atlantis'),
    ({'factors': {'vehicle': ['jumbo']}}, 'jumbo'),
    ({'factors': {'wind_speed': [[1, 2]]}}, 'factors.wind_speed[0]'),
    ({'factors': {'turbulence': ['strong']}}, 'factors.turbulence[0]'),
    ({'factors': {'turbulence': [-1.0]}}, 'turbulence'),
    ({'factors': {'seed': [1.5]}}, 'factors.seed[0]'),
    ({'factors': {'seed': [1, 1]}}, 'listed twice'),
    ({'factors': {'seed': []}}, 'factors.seed'),
    ({'factors': {'params': ['missing.yaml']}}, 'missing.yaml'),
    ({'factors': {'options': ['--out elsewhere']}}, '--out'),
    ({'factors': {'options': ['--no-such-option']}}, '--no-such-option'),
    ({'factors': {'options': ['--goal 1 1']}}, '--goal'),
    ({'factors': {'options': ['"unclosed']}}, 'factors.options[0]'),
    ({'factors': {'seed': [1]}, 'exclude': [{'colour': 'red'}]}, "unknown factor 'colour'"),
    ({'factors': {'seed': [1]}, 'exclude': [{'seed': 1}]}, 'leaves no mission'),
    ({'factors': {'seed': [1]}, 'include': ['seed=2']}, 'include[0]'),
    ({'factors': {'seed': [1]}, 'timeout_s': 0}, 'timeout_s'),
    ({'factors': []}, 'factors'),
    ('factors: [unclosed', 'not valid YAML'),
])
def test_a_bad_spec_is_refused_naming_the_entry(tmp_path, capsys, data, named):
    assert named in refusal(tmp_path, capsys, data)


def test_the_core_engine_refuses_what_it_cannot_fly_before_anything_runs(tmp_path, capsys):
    spec = write_spec(tmp_path, {'factors': {'options': ['', '--odom-noise mocap']}})
    assert cli.main([str(spec), '--out', str(tmp_path / 'out'), '--engine', 'core']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--odom-noise' in err and 'graph' in err


def test_bad_command_lines_are_refused(tmp_path, capsys):
    spec = write_spec(tmp_path, {'factors': {'seed': [1]}})
    for argv in ([str(spec), '--max-parallel', '0'], [str(spec), '--engine', 'warp'],
                 [str(spec), '--resume', '--out', str(tmp_path / 'none')],
                 [str(tmp_path / 'absent.yaml')]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and err.startswith('quad-batch: ')


# Generated specs: valid and invalid values of every factor, unknown factors and keys, bad
# exclude/include entries. Each loads (and then every mission has its quad-fly options) or is
# refused with one line.
VALUES = {
    'world': st.sampled_from(['default', 'maze', 'atlantis', 'missing.json', 3, '']),
    'vehicle': st.sampled_from(['meam620', 'crazyflie', 'jumbo', None]),
    'wind_speed': st.one_of(st.lists(st.floats(-3, 3), min_size=3, max_size=3),
                            st.lists(st.integers(-2, 2), max_size=4), st.just('calm')),
    'turbulence': st.one_of(st.floats(0, 1), st.floats(-1, -0.01), st.just(float('nan'))),
    'seed': st.one_of(st.integers(0, 50), st.integers(-5, -1), st.just(True)),
    'options': st.sampled_from(['', '--odom-noise mocap', '--odom-latency 2', '--out x',
                                '--total-time -1', '--warp 9']),
    'colour': st.just('red'),
}


@st.composite
def specs(draw):
    names = draw(st.lists(st.sampled_from(sorted(VALUES)), min_size=1, max_size=3, unique=True))
    factors = {name: draw(st.lists(VALUES[name], min_size=1, max_size=2)) for name in names}
    data = {'factors': factors}
    if draw(st.booleans()):
        name = draw(st.sampled_from(names))
        data['exclude'] = [{name: draw(VALUES[name])}]
    if draw(st.booleans()):
        data['timeout_s'] = draw(st.sampled_from([30, 0, -3, 'long']))
    return data


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs())
def test_a_generated_spec_loads_or_is_refused_with_one_line(data):
    try:
        spec = spec_from_mapping(data, pathlib.Path('/nonexistent/spec.yaml'))
    except SpecError as error:
        assert str(error).strip() and '\n' not in str(error)
        return
    assert set(data['factors']) <= set(FACTORS)
    assert spec.missions and all(m.argv is not None for m in spec.missions)
    assert spec.timeout_s > 0
