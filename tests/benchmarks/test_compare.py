"""benchmarks/compare.py: a ratio that fell by more than the tolerance is named, a missing
benchmark result or ratio is reported, and either fails the comparison (exit 1)."""
import importlib.util
import json
import sys

import pytest

from tests.foundation.test_layers import REPOSITORY

BENCHMARKS = REPOSITORY / 'benchmarks'


@pytest.fixture(scope='module')
def compare():
    sys.path.insert(0, str(BENCHMARKS))  # compare.py imports its sibling common.py
    try:
        spec = importlib.util.spec_from_file_location('bench_compare', BENCHMARKS / 'compare.py')
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # its dataclass looks its module up there
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCHMARKS))
    return module


REFERENCE = {'closed_loop': {'controller_speedup_over_python': 10.0,
                             'closed_loop_speedup_over_python': 3.0},
             'sim': {'speedup_vs_rotorpy_aero_100hz': 50.0}}


def test_ratios_within_the_tolerance_hold(compare):
    run = {'closed_loop': {'controller_speedup_over_python': 8.6,  # -14 %: held
                           'closed_loop_speedup_over_python': 3.5},
           'sim': {'speedup_vs_rotorpy_aero_100hz': 50.0}}
    outcome = compare.compare(REFERENCE, run)
    assert outcome.passed and not outcome.fallen and not outcome.missing
    assert len(outcome.held) == 3


def test_a_fallen_ratio_is_named(compare):
    run = {'closed_loop': {'controller_speedup_over_python': 8.4,  # -16 %
                           'closed_loop_speedup_over_python': 3.0},
           'sim': {'speedup_vs_rotorpy_aero_100hz': 20.0}}
    outcome = compare.compare(REFERENCE, run)
    assert not outcome.passed
    assert len(outcome.fallen) == 2
    assert 'controller_speedup_over_python' in outcome.fallen[0] and '-16%' in outcome.fallen[0]
    assert outcome.fallen[1].startswith('sim: speedup_vs_rotorpy_aero_100hz')


def test_a_missing_result_or_ratio_is_reported(compare):
    run = {'closed_loop': {'controller_speedup_over_python': 10.0}}
    outcome = compare.compare(REFERENCE, run)
    assert not outcome.passed and not outcome.fallen
    assert any('closed_loop_speedup_over_python' in m for m in outcome.missing)
    assert any(m.startswith('sim: no result') for m in outcome.missing)
    outcome = compare.compare(REFERENCE, {**run, 'sim': None})
    assert any(m == 'sim: its result has no ratios' for m in outcome.missing)


def test_a_ratio_without_a_reference_is_listed_not_held(compare):
    run = {'closed_loop': {'controller_speedup_over_python': 10.0,
                           'closed_loop_speedup_over_python': 3.0, 'new_one': 2.0},
           'sim': {'speedup_vs_rotorpy_aero_100hz': 50.0}, 'flight': {'x': 0.5}}
    outcome = compare.compare(REFERENCE, run)
    assert outcome.passed
    assert outcome.unreferenced == ['closed_loop: new_one 2', 'flight: x 0.5']


def test_the_script_exits_non_zero_naming_what_fell(compare, tmp_path, capsys):
    results = tmp_path / 'results'
    results.mkdir()
    (results / 'closed_loop.json').write_text(json.dumps({'core': {}, 'ratios': {
        'controller_speedup_over_python': 1.0, 'closed_loop_speedup_over_python': 3.0}}))
    reference = tmp_path / 'reference.json'
    reference.write_text(json.dumps({'_about': 'a comment entry is skipped', **REFERENCE}))
    assert compare.main(['--results', str(results), '--reference', str(reference)]) == 1
    out = capsys.readouterr().out
    assert 'closed_loop: controller_speedup_over_python fell to 1 from 10' in out
    assert 'sim: no result' in out and out.rstrip().endswith('FAILED')
    (results / 'sim.json').write_text(json.dumps({'ratios': {
        'speedup_vs_rotorpy_aero_100hz': 49.0}}))
    reference.write_text(json.dumps({'sim': REFERENCE['sim']}))
    assert compare.main(['--results', str(results), '--reference', str(reference)]) == 0


def test_the_committed_reference_is_readable_and_positive(compare):
    reference = json.loads(compare.REFERENCE.read_text())
    ratios = [v for k, section in reference.items() if not k.startswith('_')
              for v in section.values()]
    assert ratios and all(isinstance(v, float) and v > 0 for v in ratios)
