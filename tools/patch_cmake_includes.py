"""Point the ros-jazzy wheels' exported cmake files at this interpreter's include directories.

The wheels were built in a manylinux container; their `*Export.cmake` files list that machine's
Python and numpy include directories, which do not exist here. Idempotent: files that already
name the right directories are left untouched.

    usage: python tools/patch_cmake_includes.py VENV
"""
import pathlib
import sys
import sysconfig

import numpy

BUILD_MACHINE_PYTHON = '/opt/python/cp311-cp311/include/python3.11'
BUILD_MACHINE_NUMPY = '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include'


def patch(share: pathlib.Path) -> int:
    replacements = {
        BUILD_MACHINE_NUMPY: numpy.get_include(),
        BUILD_MACHINE_PYTHON: sysconfig.get_paths()['include'],
    }
    patched = 0
    for path in share.rglob('*.cmake'):
        text = path.read_text()
        if not any(old in text for old in replacements):
            continue
        for old, new in replacements.items():
            text = text.replace(old, new)
        path.write_text(text)
        patched += 1
    return patched


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    share = pathlib.Path(sys.argv[1]) / 'share'
    if not share.is_dir():
        sys.exit(f'patch_cmake_includes: {share} does not exist (is {sys.argv[1]} a venv?)')
    print(f'patch_cmake_includes: rewrote {patch(share)} cmake files under {share}')


if __name__ == '__main__':
    main()
