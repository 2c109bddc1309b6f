"""Where the shipped configuration is: worlds, vehicles and node parameter files (pure: no ROS).

Run from a checkout, it is the repository's config/ directory. Installed (colcon, without
--symlink-install), config/ is the ament package `quadflight_config`, whose files land in
share/quadflight_config/ and are found through the ament index (AMENT_PREFIX_PATH), so that no
path depends on the checkout's layout. $QUADFLIGHT_CONFIG_DIR overrides both.

Worlds and vehicles are named by a file path or by the name of a shipped one: 'default' is
config/worlds/default.json, 'crazyflie' is config/vehicles/crazyflie.yaml.
"""
import os
import pathlib

from quad_config.fields import ConfigError

CONFIG_PACKAGE = 'quadflight_config'
CONFIG_DIR_VARIABLE = 'QUADFLIGHT_CONFIG_DIR'
WORLDS = 'worlds'
VEHICLES = 'vehicles'
_SUFFIXES = {WORLDS: '.json', VEHICLES: '.yaml'}
# This file is <checkout>/src/quad_config/quad_config/paths.py in a checkout.
_CHECKOUT_CONFIG = pathlib.Path(__file__).resolve().parents[3] / 'config'


def _is_config_package(directory: pathlib.Path) -> bool:
    manifest = directory / 'package.xml'
    return manifest.is_file() and f'<name>{CONFIG_PACKAGE}</name>' in manifest.read_text()


def config_dir() -> pathlib.Path:
    """The directory of the shipped configuration; ConfigError when there is none."""
    override = os.environ.get(CONFIG_DIR_VARIABLE)
    if override:
        return pathlib.Path(override)
    if _is_config_package(_CHECKOUT_CONFIG):
        return _CHECKOUT_CONFIG
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        raise ConfigError(f'no configuration directory: not run from a checkout, no '
                          f'ament_index_python to find {CONFIG_PACKAGE}, and '
                          f'{CONFIG_DIR_VARIABLE} is not set') from None
    try:
        return pathlib.Path(get_package_share_directory(CONFIG_PACKAGE))
    except PackageNotFoundError:
        raise ConfigError(f'no configuration directory: not run from a checkout, the package '
                          f'{CONFIG_PACKAGE} is not installed under AMENT_PREFIX_PATH, and '
                          f'{CONFIG_DIR_VARIABLE} is not set') from None


def shipped_names(kind: str) -> list:
    """The names of the shipped worlds or vehicles (`kind` WORLDS or VEHICLES)."""
    directory = config_dir() / kind
    return sorted(p.stem for p in directory.glob('*' + _SUFFIXES[kind]))


def resolve(spec, kind: str) -> pathlib.Path:
    """The file `spec` names: a bare name (no directory, no suffix) that is not a file here is
    the shipped world or vehicle of that name (ConfigError listing the shipped ones if there is
    none); anything else is a path, read and checked by the caller."""
    text = str(spec)
    if not text:
        raise ConfigError(f'an empty name is not a {kind[:-1]}: give a file or one of '
                          f'{", ".join(shipped_names(kind))}')
    path = pathlib.Path(text)
    if path.exists() or len(path.parts) > 1 or path.suffix:
        return path
    candidate = config_dir() / kind / (text + _SUFFIXES[kind])
    if candidate.exists():
        return candidate
    raise ConfigError(f'{text!r} is not a file and not a shipped {kind[:-1]} (shipped: '
                      f'{", ".join(shipped_names(kind))})')


def config_file(name: str) -> pathlib.Path:
    """A file of the configuration directory, e.g. 'planner.yaml'."""
    return config_dir() / name
