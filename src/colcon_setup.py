"""Shared setup() for the ament_python packages under src/, for colcon users.

The single list of console scripts is the repository's pyproject.toml; each package takes the
scripts whose module lives in it, so pip and colcon installs offer the same commands.
"""
import pathlib
import tomllib
import xml.etree.ElementTree as ElementTree

from setuptools import find_packages, setup

REPOSITORY = pathlib.Path(__file__).resolve().parents[1]


def console_scripts(package_name):
    """The `name = module:function` entries of pyproject.toml that belong to one package."""
    with open(REPOSITORY / 'pyproject.toml', 'rb') as stream:
        scripts = tomllib.load(stream)['project']['scripts']
    return [f'{name} = {target}' for name, target in scripts.items()
            if target.split('.')[0] == package_name]


def setup_package(package_name):
    """setup() for the package in src/<package_name>, described by its package.xml."""
    package_xml = REPOSITORY / 'src' / package_name / 'package.xml'
    description = ElementTree.parse(package_xml).getroot().findtext('description')
    setup(
        name=package_name,
        version='0.1.0',
        packages=find_packages(include=[package_name, package_name + '.*']),
        data_files=[
            ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
            ('share/' + package_name, ['package.xml']),
        ],
        install_requires=['setuptools'],
        zip_safe=True,
        maintainer='quadflight developers',
        maintainer_email='dev@quadflight.example.org',
        description=description,
        license='MIT',
        entry_points={'console_scripts': console_scripts(package_name)},
    )
