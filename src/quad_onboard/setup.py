"""colcon / ament_python build of quad_onboard; reads nothing outside this folder.

The console scripts are also listed in the repository's pyproject.toml for pip users
(tests/foundation/test_packaging.py checks that both offer the same ones).
"""
from setuptools import find_packages, setup

PACKAGE = 'quad_onboard'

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
    description=("A swarm's simulator with every vehicle's SE(3) controller on board: the "
                 'simulator node stepping the compiled batch law inside its step.'),
    license='MIT',
    entry_points={'console_scripts': [
        'quad-onboard-node = quad_onboard.node:main',
    ]},
)
