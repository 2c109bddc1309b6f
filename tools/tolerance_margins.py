"""The margin of every tolerance in the numerical tiers, over CPU kernels (run by hand, never in
tests or CI).

Runs the unit and property tests of the cores once per configuration (the default, each OpenBLAS
kernel this CPU can execute, numba's generic target, 1 and 2 BLAS threads), with
tests/tolerance_log.py recording the largest error / tolerance of every call site, then prints
each site's worst ratio over all runs and names every site whose margin is below 10x. A rounding
tolerance's margin is 1 / its worst ratio; a statistical or model bound (marked so in a comment,
see NOT_ROUNDING) is held by the rest of its bound over its error's spread between the runs:

    .venv/bin/python tools/tolerance_margins.py [--out margins.json] [--only default,Zen]

The settings apply to this command's test runs alone. A run that fails is reported with its
failures; the others still count.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
TIERS = ['tests/quad_model', 'tests/quad_world', 'tests/quad_planner', 'tests/quad_trajectory',
         'tests/quad_control', 'tests/quad_sim', 'tests/quad_config']
CONFIGURATIONS = {
    'default': {},
    'Haswell': {'OPENBLAS_CORETYPE': 'Haswell'},
    'Zen': {'OPENBLAS_CORETYPE': 'Zen'},
    'Sandybridge': {'OPENBLAS_CORETYPE': 'Sandybridge'},
    'Prescott': {'OPENBLAS_CORETYPE': 'Prescott'},
    'numba-generic': {'NUMBA_CPU_NAME': 'generic'},
    'blas-1-thread': {'OPENBLAS_NUM_THREADS': '1'},
    'blas-2-threads': {'OPENBLAS_NUM_THREADS': '2'},
}
REQUIRED_MARGIN = 10.0
# A comment with one of these, above a check in the same block, says its tolerance bounds no
# rounding: a sampling statistic of seeded draws, or a difference the model itself makes. Such a
# check flips only if rounding moves its error across the rest of the bound, so what is held
# against REQUIRED_MARGIN is that rest over the error's spread between the runs.
NOT_ROUNDING = ('tolerance: statistical', 'tolerance: model')


def classify(site: str) -> str:
    """'rounding', or the NOT_ROUNDING kind of the check at file:line."""
    path, line = site.rsplit(':', 1)
    try:
        lines = (ROOT / path).read_text().splitlines()
    except OSError:
        return 'rounding'
    for text in reversed(lines[:int(line)]):
        if not text.strip() or text.lstrip().startswith('def '):
            break
        for kind in NOT_ROUNDING:
            if kind in text:
                return kind.split(': ')[1]
    return 'rounding'


def margin_of(site: str, ratios: list) -> tuple[str, float]:
    """(kind, margin): a rounding check's margin is 1 / its largest error ratio; another's is
    the rest of its bound over the spread of its error between the runs."""
    kind = classify(site)
    worst = max(ratios)
    if kind == 'rounding':
        return kind, 1.0 / worst if worst > 0 else float('inf')
    spread = worst - min(ratios)
    return kind, (1.0 - worst) / spread if spread > 0 else (float('inf') if worst < 1 else 0.0)


def run(name: str, settings: dict, folder: pathlib.Path) -> dict:
    log = folder / f'{name}.json'
    environment = dict(os.environ, QUADFLIGHT_TOLERANCE_LOG=str(log), **settings)
    if 'OPENBLAS_CORETYPE' in settings:  # the machine's own L2 setting belongs to its kernel
        environment.pop('OPENBLAS_L2_SIZE', None)
    command = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
               '-m', 'not graph and not ros', *TIERS]
    done = subprocess.run(command, cwd=ROOT, env=environment, capture_output=True, text=True)
    summary = (done.stdout.strip().splitlines() or ['(no output)'])[-1]
    failures = [line for line in done.stdout.splitlines() if line.startswith('FAILED')]
    print(f'{name:15s} {summary}', flush=True)
    if not log.exists():
        raise SystemExit(f'{name}: pytest wrote no tolerance log:\n{done.stdout[-2000:]}'
                         f'{done.stderr[-2000:]}')
    record = json.loads(log.read_text())
    record['failures'] = failures
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', type=pathlib.Path, default=None,
                        help='write every run and the margins as JSON here')
    parser.add_argument('--only', default=','.join(CONFIGURATIONS),
                        help='comma-separated configurations to run')
    args = parser.parse_args(argv)
    names = args.only.split(',')
    unknown = sorted(set(names) - set(CONFIGURATIONS))
    if unknown:
        parser.error(f'unknown configuration(s) {unknown}; known: {", ".join(CONFIGURATIONS)}')
    with tempfile.TemporaryDirectory() as folder:
        runs = {name: run(name, CONFIGURATIONS[name], pathlib.Path(folder)) for name in names}
    sites = sorted({site for record in runs.values() for site in record['worst']})
    rows = []
    for site in sites:
        ratios = [record['worst'].get(site, 0.0) for record in runs.values()]
        kind, margin = margin_of(site, ratios)
        worst_run = max(runs, key=lambda name: runs[name]['worst'].get(site, 0.0))
        rows.append(dict(site=site, kind=kind, worst=max(ratios), spread=max(ratios) - min(ratios),
                         margin=margin, run=worst_run))
    rows.sort(key=lambda row: row['margin'])
    print('\nlargest error / tolerance over all runs, by margin:')
    short = [row['site'] for row in rows if row['margin'] < REQUIRED_MARGIN]
    for row in rows:
        if row['worst'] > 0.001 or row['margin'] < REQUIRED_MARGIN:
            print(f"  {row['worst']:10.3g}  spread {row['spread']:9.2g}  margin "
                  f"{row['margin']:8.3g}  {row['kind']:11s} {row['site']}  ({row['run']})")
    for name, record in runs.items():
        print(f'{name}: {record["platform"]["blas_kernel"]} kernel, numba '
              f'{record["platform"]["numba_target"]}; {len(record["failures"])} failed')
        for failure in record['failures']:
            print(f'    {failure}')
    if args.out:
        args.out.write_text(json.dumps(dict(runs=runs, margins=rows), indent=1) + '\n')
    print(f'\n{len(sites)} tolerances checked; {len(short)} with a margin below '
          f'{REQUIRED_MARGIN:g}x' + (': ' + ', '.join(short) if short else ''))
    failed = any(record['failures'] for record in runs.values())
    return 1 if short or failed else 0


if __name__ == '__main__':
    sys.exit(main())
