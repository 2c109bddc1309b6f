"""What a numerical result depends on besides the code: the CPU, the BLAS library and the kernel
it chose, numba's target CPU. The fixture writers record it, and tools/tolerance_margins.py prints
it beside every run."""
import ctypes
import os
import pathlib
import platform

import numpy as np

EPS = np.finfo(np.float64).eps


def cpu_model() -> str:
    try:
        for line in pathlib.Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def blas_library() -> str:
    blas = np.show_config(mode='dicts').get('Build Dependencies', {}).get('blas', {})
    return f"{blas.get('name', '?')} {blas.get('version', '?')}"


def blas_kernel() -> str:
    """The OpenBLAS core type in use (DYNAMIC_ARCH picks it at load, OPENBLAS_CORETYPE forces
    it), or '?' for another BLAS."""
    libraries = pathlib.Path(np.__file__).parent.parent / 'numpy.libs'
    for path in sorted(libraries.glob('lib*openblas*.so*')):
        library = ctypes.CDLL(str(path))
        for name in ('scipy_openblas_get_corename64_', 'scipy_openblas_get_corename',
                     'openblas_get_corename64_', 'openblas_get_corename'):
            function = getattr(library, name, None)
            if function is not None:
                function.restype = ctypes.c_char_p
                return function().decode()
    return '?'


def numba_target() -> str:
    import llvmlite.binding
    return os.environ.get('NUMBA_CPU_NAME') or llvmlite.binding.get_host_cpu_name()


def platform_description() -> dict:
    import numba
    import scipy
    return dict(cpu=cpu_model(), python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, numba=numba.__version__, blas=blas_library(),
                blas_kernel=blas_kernel(),
                blas_threads=os.environ.get('OPENBLAS_NUM_THREADS', 'default'),
                numba_target=numba_target())


def assert_within(error, bound, what: str) -> None:
    """Assert error <= bound elementwise (both arrays of one shape, the bound from an error
    analysis); tests/tolerance_log.py records the largest error / bound of each call site."""
    error, bound = np.asarray(error, dtype=np.float64), np.asarray(bound, dtype=np.float64)
    assert np.all(error <= bound), (
        f'{what}: error {error.max():.3g} above its bound at {np.argmax(error - bound)} '
        f'(largest error / bound {np.max(error / np.where(bound > 0, bound, np.inf)):.3g})')
