"""colcon / ament_python build of quad_deconfliction; reads nothing outside this folder."""
from setuptools import find_packages, setup

PACKAGE = 'quad_deconfliction'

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
    description=('Swarm planning without collisions: space-time separation on the exact '
                 'polynomials, prioritized space-time planning and live replanning (pure Python, '
                 'no ROS).'),
    license='MIT',
    entry_points={'console_scripts': []},
)
