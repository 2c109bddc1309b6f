"""The shipped Foxglove layout parses and holds what the issue asks: a 3-D panel with the
obstacles, the paths, the vehicle and its track (and the goal tool), and plots of the position
against the reference, the tracking error and the rotor speeds. That it names only topics and
fields the graph publishes is checked against a recorded flight (tests/graph)."""
from quad_bringup.view.foxglove_layout import layout_path, layout_topics, load_layout, panel_ids
from quad_config.paths import config_dir


def test_the_layout_is_shipped_and_its_tree_holds_every_panel():
    assert layout_path().parent.parent == config_dir()
    layout = load_layout()
    assert sorted(panel_ids(layout['layout'])) == sorted(layout['configById'])
    assert {'globalVariables', 'userNodes', 'playbackConfig'} <= set(layout)


def test_the_3d_panel_shows_the_scene_and_publishes_goals():
    layout = load_layout()
    (three_d,) = [c for p, c in layout['configById'].items() if p.startswith('3D!')]
    shown = {t for t, settings in three_d['topics'].items() if settings['visible']}
    assert shown >= {'/world_markers', '/planned_path', '/trajectory_path', '/vehicle_marker',
                     '/flown_path', '/reference_marker'}
    assert three_d['followTf'] == 'base_link'
    assert three_d['publish'] == {**three_d['publish'], 'type': 'pose',
                                  'poseTopic': '/goal_pose'}


def test_the_plots_compare_position_and_reference_and_show_error_and_rotors():
    layout = load_layout()
    plots = {p: [s['value'] for s in c['paths']] for p, c in layout['configById'].items()
             if p.startswith('Plot!')}
    position = plots['Plot!position']
    for axis in 'xyz':
        assert f'/odom.pose.pose.position.{axis}' in position
        assert f'/reference.pose.pose.position.{axis}' in position
    assert '/tracking_error.position_error_norm' in plots['Plot!tracking_error']
    assert plots['Plot!rotor_speeds'] == [f'/cmd_rotor_speeds.rotor_speeds[{i}]'
                                          for i in range(4)]
    assert all(s['timestampMethod'] == 'headerStamp' for c in layout['configById'].values()
               for s in c.get('paths', ()))
    assert '/control/status' in layout_topics(layout)


def test_quad_bag_play_names_the_shipped_layout_and_quad_tools_none(tmp_path):
    # quad-bag is quad_tools' player with the layout given by the bring-up (view.replay).
    import pathlib
    import signal
    import subprocess
    import sys

    from tests.quad_tools.test_tools import write_bag
    write_bag(tmp_path / 'bag')
    lines = {}
    for name, command in (
            ('quad-bag', [str(pathlib.Path(sys.prefix) / 'bin' / 'quad-bag')]),
            ('quad_tools', [sys.executable, '-m', 'quad_tools.bag'])):
        player = subprocess.Popen([*command, 'play', str(tmp_path / 'bag'), '--foxglove', '0'],
                                  stderr=subprocess.PIPE, text=True)
        try:
            lines[name] = player.stderr.readline()
        finally:
            player.send_signal(signal.SIGINT)
            try:
                player.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                player.kill()  # leave no player behind, then fail on its exit code
                player.communicate()
        assert player.returncode == 0
    assert f'(layout: {layout_path()})' in lines['quad-bag'], lines
    assert 'Foxglove view on ws://' in lines['quad_tools'] and 'layout' not in lines['quad_tools']
