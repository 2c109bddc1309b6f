"""Property tests on the batch spec, a file the user writes: every generated spec either loads or
is refused with one line that names the file, and quad-batch then exits 2 before anything runs;
none gives a traceback. Specs are a valid one with one part replaced, deleted or added, as the
other user files are (tests/quad_bringup/test_user_files.py)."""
import yaml
from hypothesis import given

from quad_batch.cli import main as quad_batch
from quad_batch.spec import SpecError, load_spec
from tests.quad_bringup.test_user_files import PROPERTY, assert_one_line, mutated

SPEC = {'factors': {'world': ['default', 'maze'], 'vehicle': ['meam620', 'crazyflie'],
                    'wind_speed': [[0, 0, 0], [2, 0, 0]], 'turbulence': [0.0, 0.5],
                    'seed': [1, 2], 'options': ['', '--odom-noise mocap']},
        'exclude': [{'vehicle': 'meam620', 'turbulence': 0.5}],
        'include': [{'world': 'forest', 'seed': 7}],
        'timeout_s': 300}


def test_the_base_spec_loads(tmp_path):
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump(SPEC))
    # 2^6 missions, the 16 of meam620 in turbulence 0.5 excluded, one included.
    assert len(load_spec(path).missions) == 64 - 16 + 1


@PROPERTY
@given(document=mutated(SPEC))
def test_a_batch_spec_loads_or_is_refused_in_one_line(tmp_path_factory, capsys, document):
    directory = tmp_path_factory.mktemp('spec')
    path = directory / 'spec.yaml'
    path.write_text(yaml.safe_dump(document))
    try:
        load_spec(path)
    except SpecError as error:
        assert_one_line(error, path)
        capsys.readouterr()
        assert quad_batch([str(path), '--out', str(directory / 'out')]) == 2
        message = capsys.readouterr().err.strip()
        assert message.startswith('quad-batch: ') and '\n' not in message, message
        assert 'Traceback' not in message and not (directory / 'out').exists()
