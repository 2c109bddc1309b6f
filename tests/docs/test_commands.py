"""Every command of README.md and docs/*.md runs as written (tests/docs/commands.py says how),
and every synopsis names only options that its command has."""
import pathlib
import re
import subprocess
import sys

import pytest

from tests.docs.commands import (PAGES, REPOSITORY, Session, blocks, needs_a_flight,
                                 runs_something, workspace)

RUNNABLE = [page for page in PAGES if runs_something(page)]


def page_param(page: pathlib.Path):
    # A page that flies runs servers until Ctrl-C, in real time: alone (wall_clock).
    marks = [pytest.mark.ros] + ([pytest.mark.graph, pytest.mark.wall_clock]
                                 if needs_a_flight(page) else [])
    return pytest.param(page, marks=marks, id=str(page.relative_to(REPOSITORY)))


def bring_the_checkout_up_to_date():
    """`make setup` in the checkout itself, a no-op when .venv is current: a page's `make` runs
    in a workspace whose .venv is the checkout's (a symlink), and would otherwise redo a stale
    step from there, installing the workspace's paths into the checkout's .venv."""
    done = subprocess.run(['make', '--no-print-directory', 'setup'], cwd=REPOSITORY,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]


@pytest.mark.timeout(900)
@pytest.mark.parametrize('page', [page_param(page) for page in RUNNABLE])
def test_the_commands_of_the_page_run_as_written(page, tmp_path):
    bring_the_checkout_up_to_date()
    session = Session(workspace(tmp_path))
    try:
        for block in blocks(page):
            if block.language == 'sh':
                session.run_block(block)
    finally:
        session.close()


def test_every_block_of_commands_is_run_or_checked():
    # A block of commands not labelled sh (run) or text (synopsis) would be neither.
    command = re.compile(r'^(\$ |make |quad-[a-z-]+ |python |source |ros2 |colcon )', re.MULTILINE)
    unlabelled = [b.where for page in PAGES for b in blocks(page)
                  if b.language not in ('sh', 'text') and command.search(b.text)]
    assert not unlabelled, f'blocks to label sh (run) or text (synopsis): {unlabelled}'


def synopses():
    """(where, program, subcommand or None, options) of every synopsis line in a text block."""
    # The node executables have no --help of their own (their options are ROS arguments).
    scripts = {p.name for p in (pathlib.Path(sys.prefix) / 'bin').glob('quad-*')
               if not p.name.endswith('-node')}
    found = []
    for page in PAGES:
        for block in blocks(page):
            if block.language != 'text':
                continue
            current = None
            for line in block.text.splitlines():
                first = line.split()[0] if line.split() else ''
                if first in scripts:
                    current = [block.where, first, None, set()]
                    found.append(current)
                    rest = line.split()[1:]
                    if rest and re.fullmatch(r'[a-z]+', rest[0]):
                        current[2] = rest[0]
                elif not line.startswith(' '):
                    current = None
                if current is not None:
                    current[3] |= set(re.findall(r'(?<![\w-])(--?[a-z][\w-]*)', line))
    return found


@pytest.mark.parametrize('where, program, subcommand, options',
                         [pytest.param(*s, id=f'{s[0]}:{s[1]}') for s in synopses()])
def test_a_synopsis_names_only_options_its_command_has(where, program, subcommand, options):
    argv = [str(pathlib.Path(sys.prefix) / 'bin' / program), *([subcommand] if subcommand else []),
            '--help']
    done = subprocess.run(argv, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    unknown = {o for o in options if o not in done.stdout}
    assert not unknown, f'{where}: {program} has no {sorted(unknown)}'
