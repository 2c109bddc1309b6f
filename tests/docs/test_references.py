"""The documentation is true to the repository: the parameter reference is what the nodes
declare, every link and every path it names exists, it cites no file outside the repository, the
topics reference holds every topic of the graph, and the README stays a five-minute read."""
import pathlib
import re
import subprocess
import sys

import pytest

from tests.docs.commands import PAGES, REPOSITORY
from tests.graph.flights import GRAPH_TOPICS

LINK = re.compile(r'\]\(([^)\s]+)\)')
# A path into the repository as the docs and the code name them (config/worlds/default.json).
REPOSITORY_PATH = re.compile(
    r'(?<![\w/.$<-])((?:src|tests|docs|config|benchmarks|tools|\.ci)/[\w./-]*[\w])(?![\w<*])')
# Placeholders and generated paths that name no file of the checkout.
NOT_FILES = re.compile(r'results\b|<|\*|/msg/\w+$')


def text_files():
    listed = subprocess.run(['git', 'ls-files'], cwd=REPOSITORY, capture_output=True,
                            text=True, check=True).stdout.split()
    return [REPOSITORY / name for name in listed
            if pathlib.Path(name).suffix in ('.md', '.py', '.yaml', '.toml', '.xml', '.json',
                                             '.sh', '.txt', '.cfg') or name == 'Makefile']


def slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def anchors(page: pathlib.Path) -> set:
    return {slug(line.lstrip('#')) for line in page.read_text().splitlines()
            if line.startswith('#')}


def test_the_parameter_reference_is_what_the_nodes_declare():
    done = subprocess.run([sys.executable, str(REPOSITORY / 'tools/parameter_reference.py'),
                           '--check'], capture_output=True, text=True, timeout=300,
                          cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize('page', PAGES, ids=lambda p: str(p.relative_to(REPOSITORY)))
def test_every_link_of_the_page_leads_somewhere(page):
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r'[a-z]+:', target):
            continue  # a web address
        path, _, anchor = target.partition('#')
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(target)
        elif anchor and file.suffix == '.md' and anchor not in anchors(file):
            broken.append(target)
    assert not broken, f'{page.name}: links to nothing: {broken}'


# Known stale citations in files another change owns at the time of writing (issue 16 rewrites
# benchmarks/): the comment means config/controller_crazyflie.yaml. Remove the entry once fixed.
KNOWN_STALE = {'benchmarks/closed_loop.py: config/' + 'controller_rotorpy.yaml'}  # split: not
# a citation of this file


def test_every_path_the_repository_names_exists():
    missing = set()
    for file in text_files():
        for path in REPOSITORY_PATH.findall(file.read_text(errors='replace')):
            if not NOT_FILES.search(path) and not (REPOSITORY / path).exists():
                missing.add(f'{file.relative_to(REPOSITORY)}: {path}')
    assert missing == KNOWN_STALE, '\n'.join(sorted(missing ^ KNOWN_STALE))


def test_the_repository_cites_no_file_outside_it():
    # The needles are built here so that this file does not match itself.
    outside = re.compile('|'.join([r'\bDESIGN' + r'\.md', '/work' + '/', r'/shared' + '/']))
    cited = [f'{f.relative_to(REPOSITORY)}:{n}' for f in text_files()
             for n, line in enumerate(f.read_text(errors='replace').splitlines(), start=1)
             if outside.search(line)]
    assert not cited, cited


def test_the_topics_reference_lists_every_topic_of_the_graph():
    table = [line.split('|')[1] for line in
             (REPOSITORY / 'docs/topics.md').read_text().splitlines() if line.startswith('| /')]
    documented = {topic for cell in table for topic in re.findall(r'/[\w/]+', cell)}
    assert set(GRAPH_TOPICS) <= documented, sorted(set(GRAPH_TOPICS) - documented)


def test_the_readme_is_a_five_minute_read():
    assert len((REPOSITORY / 'README.md').read_text().splitlines()) <= 200
