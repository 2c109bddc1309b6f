"""Hold the ratios of the last benchmark run against the committed reference ratios.

Each benchmark writes its figures over baselines measured in the same run (higher is better)
under 'ratios' in benchmarks/results/<name>.json; benchmarks/reference_ratios.json holds the
reference value of each, from a dated `make bench` run. A ratio that fell by more than the
tolerance (15 %) below its reference is named, and so is every referenced benchmark without a
result, or result without a referenced ratio; the exit status is then 1. Ratios that have no
reference yet are listed, not held (add them to the reference from a whole `make bench` run).
Ratios, not absolute figures: the machine is shared, and a ratio to a baseline of the same run
cancels most of its load.

    .venv/bin/python benchmarks/compare.py [--results DIR] [--reference FILE] [--tolerance 0.15]

`make bench-compare` runs it; `make bench` runs it after the benchmarks.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

from common import RESULTS_DIR, ROOT

REFERENCE = ROOT / 'benchmarks' / 'reference_ratios.json'
TOLERANCE = 0.15  # a ratio may fall 15 % below its reference before it counts as fallen


@dataclasses.dataclass
class Comparison:
    """What a run's ratios say against the reference: each list holds readable lines."""

    fallen: list = dataclasses.field(default_factory=list)
    missing: list = dataclasses.field(default_factory=list)
    held: list = dataclasses.field(default_factory=list)
    unreferenced: list = dataclasses.field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not (self.fallen or self.missing)


def compare(reference: dict, run: dict, tolerance: float = TOLERANCE) -> Comparison:
    """`reference` {benchmark: {ratio: value}} against `run` {benchmark: {ratio: value}, or
    None for a result file without ratios}."""
    outcome = Comparison()
    for benchmark, expected in sorted(reference.items()):
        ratios = run.get(benchmark, 'absent')
        if ratios == 'absent':
            outcome.missing.append(f'{benchmark}: no result (benchmarks/results/'
                                   f'{benchmark}.json; did it fail or not run?)')
            continue
        if ratios is None:
            outcome.missing.append(f'{benchmark}: its result has no ratios')
            continue
        for name, value in sorted(expected.items()):
            if name not in ratios:
                outcome.missing.append(f'{benchmark}: no ratio {name!r} in the result')
            elif ratios[name] < (1.0 - tolerance) * value:
                outcome.fallen.append(f'{benchmark}: {name} fell to {ratios[name]:.3g} from '
                                      f'{value:.3g} ({ratios[name] / value - 1.0:+.0%})')
            else:
                outcome.held.append(f'{benchmark}: {name} {ratios[name]:.3g} (reference '
                                    f'{value:.3g}, {ratios[name] / value - 1.0:+.0%})')
    for benchmark, ratios in sorted(run.items()):
        for name in sorted(ratios or {}):
            if name not in reference.get(benchmark, {}):
                outcome.unreferenced.append(f'{benchmark}: {name} {ratios[name]:.3g}')
    return outcome


def load_run(directory: pathlib.Path) -> dict:
    """{benchmark: its ratios (None when the file has none)} of every result file there."""
    run = {}
    for path in sorted(directory.glob('*.json')):
        run[path.stem] = json.loads(path.read_text()).get('ratios')
    return run


def report(outcome: Comparison) -> str:
    sections = (('fell by more than the tolerance', outcome.fallen),
                ('missing', outcome.missing), ('held', outcome.held),
                ('not held (no reference ratio yet)', outcome.unreferenced))
    lines = []
    for title, entries in sections:
        if entries:
            lines.append(f'{title}:')
            lines.extend(f'  {entry}' for entry in entries)
    lines.append('benchmark ratios: ' + ('all held' if outcome.passed else 'FAILED'))
    return '\n'.join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--results', type=pathlib.Path, default=RESULTS_DIR)
    parser.add_argument('--reference', type=pathlib.Path, default=REFERENCE)
    parser.add_argument('--tolerance', type=float, default=TOLERANCE)
    args = parser.parse_args(argv)
    try:
        reference = json.loads(args.reference.read_text())
    except (OSError, ValueError) as error:
        print(f'compare: cannot read the reference ratios {args.reference}: {error}',
              file=sys.stderr)
        return 2
    outcome = compare({k: v for k, v in reference.items() if not k.startswith('_')},
                      load_run(args.results), args.tolerance)
    print(report(outcome))
    return 0 if outcome.passed else 1


if __name__ == '__main__':
    sys.exit(main())
