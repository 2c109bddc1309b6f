"""The batch's summary: success rate and figures per factor level, the worst missions, and plots
of the outcomes against each factor, as a self-contained HTML page (PNG embedded as data) and a
Markdown twin with the same tables (its plots beside it as PNG files). No Ray, no rclpy.
"""
from __future__ import annotations

import base64
import html
import io
import math
import pathlib

SUMMARY_MD, SUMMARY_HTML, PLOTS_DIR = 'summary.md', 'summary.html', 'plots'
WORST_KEPT = 10  # missions listed as the worst
PLOTTED = (('tracking_rms_m', 'tracking RMS [m]'), ('tracking_max_m', 'tracking max [m]'),
           ('min_clearance_m', 'minimum clearance [m]'))


def level_of(row: dict, factor: str) -> str:
    """A row's level of `factor` as text; '(default)' where the mission left it to quad-fly."""
    value = row[factor]
    return '(default)' if value is None or value == '' else str(value)


def _mean(values) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return sum(values) / len(values) if values else math.nan


def _figure(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return f'{value:.{digits}g}' if isinstance(value, float) else str(value)


def level_rows(rows: list, factor: str) -> list:
    """[(level, missions, succeeded, success rate, mean RMS, worst max, least clearance)]."""
    levels = {}
    for row in rows:
        levels.setdefault(level_of(row, factor), []).append(row)
    table = []
    for level, group in levels.items():
        done = sum(row['status'] == 'succeeded' for row in group)
        maxima = [r['tracking_max_m'] for r in group if r['tracking_max_m'] is not None]
        clear = [r['min_clearance_m'] for r in group if r['min_clearance_m'] is not None]
        table.append((level, len(group), done, done / len(group),
                      _mean(r['tracking_rms_m'] for r in group),
                      max(maxima) if maxima else None, min(clear) if clear else None))
    return table


def worst_missions(rows: list, kept: int = WORST_KEPT) -> list:
    """Failed missions first, then the largest tracking error."""
    def badness(row):
        rms = row['tracking_rms_m']
        return (row['status'] == 'succeeded', -(rms if rms is not None else math.inf))
    return sorted(rows, key=badness)[:kept]


def _markdown_table(header, body) -> list:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(_figure(c) if not isinstance(c, str) else c.replace('|', '/')
                                for c in line) + ' |' for line in body]
    return lines


LEVEL_HEADER = ('level', 'missions', 'succeeded', 'success rate', 'mean tracking RMS [m]',
                'worst tracking max [m]', 'least clearance [m]')
WORST_HEADER = ('mission', 'status', 'reason', 'tracking RMS [m]', 'tracking max [m]',
                'factors')


def _worst_body(rows, factors) -> list:
    return [(row['mission_id'], row['status'], row['reason'] or '', row['tracking_rms_m'],
             row['tracking_max_m'], ' '.join(f'{f}={level_of(row, f)}' for f in factors))
            for row in worst_missions(rows)]


def _headline(rows) -> str:
    done = sum(row['status'] == 'succeeded' for row in rows)
    failed = len(rows) - done
    return (f'{len(rows)} missions: {done} succeeded, {failed} did not '
            f'(success rate {done / len(rows):.1%}).')


def plot_factor(rows: list, factor: str) -> bytes:
    """A PNG of each plotted outcome against the levels of `factor` (failed missions red)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    levels = list(dict.fromkeys(level_of(row, factor) for row in rows))
    figure, axes = pyplot.subplots(1, len(PLOTTED), figsize=(4 * len(PLOTTED), 3.2))
    for axis, (column, label) in zip(axes, PLOTTED):
        for ok, color in ((True, 'tab:blue'), (False, 'tab:red')):
            points = [(levels.index(level_of(r, factor)), r[column]) for r in rows
                      if (r['status'] == 'succeeded') == ok and r[column] is not None]
            if points:
                axis.scatter(*zip(*points), color=color, s=14,
                             label='succeeded' if ok else 'not succeeded')
        axis.set_xticks(range(len(levels)), [level[:18] for level in levels], rotation=20,
                        fontsize=7)
        axis.set_xlim(-0.5, len(levels) - 0.5)
        axis.set_ylabel(label)
        axis.set_xlabel(factor)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=7)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format='png', dpi=90)
    pyplot.close(figure)
    return buffer.getvalue()


def _html_table(header, body) -> str:
    cells = ''.join(f'<th>{html.escape(h)}</th>' for h in header)
    lines = [f'<tr>{cells}</tr>']
    for line in body:
        lines.append('<tr>' + ''.join(
            f'<td>{html.escape(c if isinstance(c, str) else _figure(c))}</td>' for c in line)
            + '</tr>')
    return '<table>' + ''.join(lines) + '</table>'


STYLE = ('body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:'
         'collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:13px}'
         'th{background:#eee}')


def write_summary(rows: list, factors, out_dir, title: str = 'quad-batch summary') -> list:
    """summary.md (plots in plots/) and summary.html (plots embedded); returns their paths."""
    out_dir = pathlib.Path(out_dir)
    (out_dir / PLOTS_DIR).mkdir(exist_ok=True)
    markdown = [f'# {title}', '', _headline(rows), '']
    page = [f'<h1>{html.escape(title)}</h1>', f'<p>{html.escape(_headline(rows))}</p>']
    for factor in factors:
        body = level_rows(rows, factor)
        png = plot_factor(rows, factor)
        (out_dir / PLOTS_DIR / f'{factor}.png').write_bytes(png)
        markdown += [f'## By {factor}', '', *_markdown_table(LEVEL_HEADER, body), '',
                     f'![{factor}]({PLOTS_DIR}/{factor}.png)', '']
        data = base64.b64encode(png).decode()
        page += [f'<h2>By {html.escape(factor)}</h2>', _html_table(LEVEL_HEADER, body),
                 f'<img alt="{html.escape(factor)}" src="data:image/png;base64,{data}">']
    worst = _worst_body(rows, factors)
    markdown += ['## Worst missions', '', *_markdown_table(WORST_HEADER, worst), '']
    page += ['<h2>Worst missions</h2>', _html_table(WORST_HEADER, worst)]
    paths = [out_dir / SUMMARY_MD, out_dir / SUMMARY_HTML]
    paths[0].write_text('\n'.join(markdown))
    paths[1].write_text(f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>'
                        f'{html.escape(title)}</title><style>{STYLE}</style></head><body>'
                        + '\n'.join(page) + '</body></html>\n')
    return paths
