"""The set-up delivers what the README promises: every console script exists and imports, colcon
users get the same scripts, every ROS package has a valid manifest, and CI runs `make test`."""
import importlib
import pathlib
import sys
import tomllib
import xml.etree.ElementTree as ElementTree

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
SCRIPTS = tomllib.loads((REPOSITORY / 'pyproject.toml').read_text())['project']['scripts']
PYTHON_PACKAGES = sorted(p.parent.name for p in (REPOSITORY / 'src').glob('*/setup.py'))


@pytest.mark.parametrize('script', sorted(SCRIPTS))
def test_console_script_is_installed_and_imports(script):
    module_name, function_name = SCRIPTS[script].split(':')
    module = importlib.import_module(module_name)
    assert callable(getattr(module, function_name))
    assert (pathlib.Path(sys.prefix) / 'bin' / script).exists(), f'{script} not in the venv'


def test_colcon_packages_offer_the_same_scripts():
    sys.path.insert(0, str(REPOSITORY / 'src'))
    try:
        import colcon_setup
    finally:
        sys.path.pop(0)
    colcon = set()
    for package in PYTHON_PACKAGES:
        colcon.update(colcon_setup.console_scripts(package))
    assert colcon == {f'{name} = {target}' for name, target in SCRIPTS.items()}


@pytest.mark.parametrize('package', PYTHON_PACKAGES + ['quad_msgs'])
def test_package_manifest_names_the_package(package):
    root = ElementTree.parse(REPOSITORY / 'src' / package / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == package
    assert root.findtext('description').strip()
    build_type = root.find('export/build_type').text
    assert build_type == ('ament_cmake' if package == 'quad_msgs' else 'ament_python')
    if build_type == 'ament_python':
        assert (REPOSITORY / 'src' / package / 'resource' / package).exists()
        assert (REPOSITORY / 'src' / package / package / '__init__.py').exists()


def test_ci_runs_the_readme_test_command():
    lines = [line.strip() for line in (REPOSITORY / '.ci/run').read_text().splitlines()
             if line.strip() and not line.startswith('#')]
    assert lines[-1] == 'make test'
    assert 'make test' in (REPOSITORY / 'README.md').read_text()


TOOLS = sorted(name for name in SCRIPTS if not name.endswith('-node'))


@pytest.mark.parametrize('script', TOOLS)
def test_tool_usage_errors_are_one_line_with_exit_code_2(script):
    import subprocess
    executable = str(pathlib.Path(sys.prefix) / 'bin' / script)
    bad = subprocess.run([executable, '--no-such-option'], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2, bad.stderr
    assert bad.stderr.startswith(f'{script}: ') and len(bad.stderr.strip().splitlines()) == 1
    helped = subprocess.run([executable, '--help'], capture_output=True, text=True, timeout=60)
    assert helped.returncode == 0 and 'usage:' in helped.stdout
