"""colcon / ament_python build of quad_bringup; reads nothing outside this folder.

The console scripts are also listed in the repository's pyproject.toml for pip users
(tests/foundation/test_packaging.py checks that both offer the same ones).
"""
from setuptools import find_packages, setup

PACKAGE = 'quad_bringup'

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
    description=('Orchestrator, rosbag2 recorder and player, topic tools and flight report of '
                 'quadflight.'),
    license='MIT',
    entry_points={'console_scripts': [
        'quad-fly = quad_bringup.fly:main',
        'quad-record = quad_bringup.record:main',
        'quad-bag = quad_bringup.bag:main',
        'quad-topic = quad_bringup.topic:main',
        'quad-foxglove = quad_bringup.foxglove_bridge:main',
    ]},
)
