"""colcon / ament_python build of quad_batch; reads nothing outside this folder.

The console script is also listed in the repository's pyproject.toml for pip users
(tests/foundation/test_packaging.py checks that both offer the same ones).
"""
from setuptools import find_packages, setup

PACKAGE = 'quad_batch'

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
    description='Batches of quad-fly missions on Ray, with a table and a summary of outcomes.',
    license='MIT',
    entry_points={'console_scripts': [
        'quad-batch = quad_batch.cli:main',
    ]},
)
