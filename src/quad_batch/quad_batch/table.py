"""The batch's table: one row per mission, its factors and outcomes, read from each mission's
outcome.json and report.json (no Ray, no rclpy), written as CSV and Parquet.

Figures are rounded to what they mean: positions and errors to 1 um, times to 1 us. The core
engine's rows repeat exactly; a graph mission's figures move by micrometres from run to run
(its switch time follows the wall clock: quad_batch.core_engine and docs/batch.md say why).
"""
from __future__ import annotations

import csv
import json
import pathlib
import typing

from quad_batch.runner import OUTCOME_FILE, REPORT_FILE
from quad_batch.spec import BatchSpec, MissionSpec

TABLE_CSV, TABLE_PARQUET = 'missions.csv', 'missions.parquet'
# Outcome columns: (name, type, digits after the point or None).
OUTCOMES = (
    ('status', str, None), ('reason', str, None), ('reached', bool, None),
    ('crashed', bool, None), ('tracking_rms_m', float, 6), ('tracking_max_m', float, 6),
    ('min_clearance_m', float, 6), ('replans', int, None), ('final_distance_m', float, 6),
    ('flight_sim_time_s', float, 6), ('wall_time_s', float, 3), ('engine', str, None),
)
TIMING_COLUMNS = ('wall_time_s', 'flight_sim_time_s')
"""Columns that differ between two runs of the same spec: the wall time, and the graph's sim
time from the goal to the end of the flight (the switch time and the moment the orchestrator
judges the vehicle settled both follow the wall clock)."""


def factor_text(value) -> typing.Any:
    """A factor value as a table cell: numbers and strings as they are, lists as JSON."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def _read(path: pathlib.Path) -> typing.Optional[dict]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _round(value, digits):
    return None if value is None else round(float(value), digits)


def mission_row(mission: MissionSpec, factor_names, folder: pathlib.Path) -> dict:
    """The row of one mission from its folder (outcomes None where the mission left none)."""
    outcome = _read(folder / OUTCOME_FILE) or {}
    report = _read(folder / REPORT_FILE) or {}
    row = {'mission_id': mission.mission_id}
    row.update({name: factor_text(mission.factors.get(name)) for name in factor_names})
    flight_time = report.get('flight_sim_time_s')
    values = {
        'status': outcome.get('status', 'not run'), 'reason': outcome.get('reason', ''),
        'reached': bool(report.get('reached_goal', False)),
        'crashed': bool(report.get('crashed', False)),
        'tracking_rms_m': report.get('tracking_error_rms_m'),
        'tracking_max_m': report.get('tracking_error_max_m'),
        'min_clearance_m': report.get('min_clearance_m'),
        'replans': len(report.get('replans') or []),
        'final_distance_m': report.get('final_distance_to_goal_m'),
        'flight_sim_time_s': flight_time, 'wall_time_s': outcome.get('wall_time_s'),
        'engine': outcome.get('engine', ''),
    }
    for name, _, digits in OUTCOMES:
        value = values[name]
        row[name] = _round(value, digits) if digits is not None else value
    return row


def build_rows(spec: BatchSpec, missions_dir: pathlib.Path) -> list:
    """Every mission's row, in the spec's order."""
    return [mission_row(m, spec.factor_names, missions_dir / m.mission_id)
            for m in spec.missions]


def write_csv(rows: list, path) -> None:
    with open(path, 'w', newline='') as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_parquet(rows: list, path) -> None:
    import pyarrow
    import pyarrow.parquet
    columns = {name: [row[name] for row in rows] for name in rows[0]}
    table = pyarrow.table({name: pyarrow.array([None if isinstance(v, float) and v != v
                                                else v for v in values])
                           for name, values in columns.items()})
    pyarrow.parquet.write_table(table, path)


def write_tables(rows: list, out_dir) -> list:
    out_dir = pathlib.Path(out_dir)
    paths = [out_dir / TABLE_CSV, out_dir / TABLE_PARQUET]
    write_csv(rows, paths[0])
    write_parquet(rows, paths[1])
    return paths
