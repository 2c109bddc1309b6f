"""colcon / ament_python build of quad_crazyswarm; reads nothing outside this folder.

The console scripts are also listed in the repository's pyproject.toml for pip users
(tests/foundation/test_packaging.py checks that both offer the same ones).
"""
from setuptools import find_packages, setup

PACKAGE = 'quad_crazyswarm'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=[PACKAGE, PACKAGE + '.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quadflight developers',
    maintainer_email='dev@quadflight.example.org',
    description=('A Crazyswarm2 crazyflie_server for the simulator (quad-fly --crazyswarm2): '
                 'simulated Crazyflies with the firmware\'s high-level commander on board.'),
    license='MIT',
    entry_points={'console_scripts': []},
)
