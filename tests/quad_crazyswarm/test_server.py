"""`quad-fly --crazyswarm2`: a bad crazyflies.yaml or an existing bag is one line and exit 2,
before anything starts."""
import pytest

from quad_bringup.mission.fly import main


@pytest.mark.parametrize('text, message', [
    ('fileversion: 2\nrobots: {}\n', 'fileversion 2 is not supported'),
    ('fileversion: 3\nrobots:\n  cf1: {enabled: true, uri: u, initial_position: [0, 0, 0], '
     'type: cf21}\n', "type 'cf21' is not one of robot_types"),
])
def test_a_bad_file_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / 'crazyflies.yaml'
    path.write_text(text)
    assert main(['--crazyswarm2', str(path), '--out', str(tmp_path / 'out')]) == 2
    error = capsys.readouterr().err
    assert message in error and error.startswith('quad-fly: ') and error.count('\n') == 1


def test_an_existing_bag_is_never_overwritten(tmp_path, capsys):
    (tmp_path / 'bag').mkdir()
    assert main(['--crazyswarm2', '--record', '--out', str(tmp_path)]) == 2
    assert 'already exists' in capsys.readouterr().err


def test_a_mission_option_is_refused(tmp_path, capsys):
    assert main(['--crazyswarm2', '--world', 'maze', '--out', str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert '--world does not apply' in error and error.count('\n') == 1
