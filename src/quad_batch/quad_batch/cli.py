"""`quad-batch`: fly a matrix of quad-fly missions on Ray and tabulate their outcomes.

    quad-batch SPEC.yaml [--out DIR] [--address ADDR] [--resume] [--max-parallel N]
               [--engine graph|core]

The spec (quad_batch.spec) is checked whole before anything runs. DIR (default
out/batch-<time>) receives missions/<id>/ (each mission's quad-fly output, its outcome.json),
missions.csv and missions.parquet (one row per mission), summary.md and summary.html. Exit code
0 when every mission succeeded, 1 when some did not (the table says why), 2 for a spec or
options that cannot run (one line naming the entry), 130 when interrupted (Ctrl-C or SIGTERM:
the finished missions are kept, and --resume runs the rest).
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import sys

from quad_batch.progress import BatchProgress
from quad_batch.runner import SUCCEEDED, MissionTask, is_done, write_outcome
from quad_batch.spec import BatchSpec, SpecError, describe, load_spec
from quad_common.cli import ArgumentParser, UsageError, bad_input

ENGINES = ('graph', 'core')
BATCH_FILE = 'batch.json'
MISSIONS_DIR = 'missions'
EXIT_OK, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 130


def parse_arguments(argv):
    parser = ArgumentParser(prog='quad-batch', description=__doc__.splitlines()[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter,
                            epilog='\n'.join(__doc__.splitlines()[5:]))
    parser.add_argument('spec', metavar='SPEC.yaml', help='the batch spec (docs/batch.md)')
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    parser.add_argument('--out', default=f'out/batch-{stamp}', help='output directory')
    parser.add_argument('--address', help='Ray cluster to join (default: RAY_ADDRESS, else a '
                        'local Ray on this machine)')
    parser.add_argument('--resume', action='store_true',
                        help='run only the missions of DIR not yet done')
    parser.add_argument('--max-parallel', type=int, metavar='N',
                        help='missions flown at once (default: the CPUs of the Ray cluster, '
                        'locally the cores)')
    parser.add_argument('--engine', choices=ENGINES, default='graph',
                        help='graph: the ROS node graph (quad-fly --in-process); core: the pure '
                        'cores in one loop without ROS')
    args = parser.parse_args(argv)
    if args.max_parallel is not None and args.max_parallel < 1:
        raise UsageError(f'--max-parallel must be >= 1, got {args.max_parallel}')
    return args


def _check_core(spec: BatchSpec) -> None:
    """Refuse, before anything runs, a mission the core engine cannot fly."""
    from quad_batch.core_engine import CoreEngineError, core_mission
    for mission in spec.missions:
        try:
            core_mission(mission.argv, '/nonexistent/quad-batch-check')
        except CoreEngineError as error:
            raise SpecError(f'mission {describe(mission.factors)}: {error}') from None


def _prepare_out(out: pathlib.Path, spec: BatchSpec, engine: str, resume: bool) -> None:
    """Write DIR/batch.json; refuse to mix batches or engines in one folder."""
    path = out / BATCH_FILE
    if path.exists() and not resume:
        raise SpecError(f'{out} already holds a batch: give --resume, or another --out')
    if resume and not path.exists():
        raise SpecError(f'--resume: {out} holds no batch ({BATCH_FILE})')
    if resume:
        earlier = json.loads(path.read_text())
        if earlier.get('engine') != engine:
            raise SpecError(f'--resume: {out} was flown with --engine {earlier.get("engine")}')
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({
        'spec': str(spec.path), 'engine': engine, 'timeout_s': spec.timeout_s,
        'missions': {m.mission_id: m.factors for m in spec.missions}}, indent=2) + '\n')


def _on_result(missions_dir: pathlib.Path):
    def handle(task: MissionTask, result: dict) -> None:
        write_outcome(missions_dir / task.mission_id, result)
        outcome = result['outcome']
        if outcome['status'] != SUCCEEDED:
            print(f'quad-batch: mission {task.mission_id} {outcome["status"]}: '
                  f'{outcome["reason"]}', file=sys.stderr, flush=True)
    return handle


def _finish(spec: BatchSpec, out: pathlib.Path) -> list:
    from quad_batch.summary import write_summary
    from quad_batch.table import build_rows, write_tables
    rows = build_rows(spec, out / MISSIONS_DIR)
    paths = write_tables(rows, out)
    paths += write_summary(rows, spec.factor_names, out, f'quad-batch: {spec.path.name}')
    return rows, paths


def main(argv=None) -> int:
    try:
        args = parse_arguments(sys.argv[1:] if argv is None else argv)
        spec = load_spec(args.spec)
        if args.engine == 'core':
            _check_core(spec)
        out = pathlib.Path(args.out)
        _prepare_out(out, spec, args.engine, args.resume)
    except (UsageError, SpecError) as error:
        return bad_input('quad-batch', ' '.join(str(error).split()))
    missions_dir = out / MISSIONS_DIR
    todo = [m for m in spec.missions if not is_done(missions_dir / m.mission_id)]
    progress = BatchProgress(len(spec.missions), skipped=len(spec.missions) - len(todo))
    print(f'quad-batch: {len(spec.missions)} missions, {len(todo)} to fly '
          f'({args.engine} engine) into {out}', file=sys.stderr, flush=True)
    completed = True
    if todo:
        from quad_batch.dispatch import run_batch
        tasks = [MissionTask(m.mission_id, m.argv, str((missions_dir / m.mission_id).resolve()),
                             spec.timeout_s, args.engine) for m in todo]
        local = not (args.address or os.environ.get('RAY_ADDRESS'))
        cpus = args.max_parallel or os.cpu_count() or 1
        completed = run_batch(tasks, _on_result(missions_dir), args.max_parallel, args.address,
                              num_cpus=cpus if local else None, progress=progress)
    rows, paths = _finish(spec, out)
    for path in paths:
        print(f'quad-batch: wrote {path}', file=sys.stderr)
    if not completed:
        return EXIT_INTERRUPTED
    return EXIT_OK if all(row['status'] == SUCCEEDED for row in rows) else EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
