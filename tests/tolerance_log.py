"""A pytest plugin, loaded only when QUADFLIGHT_TOLERANCE_LOG names a file: it records, for every
tolerance a test checks (numpy.testing.assert_allclose, pytest.approx, tests.numerics
.assert_within), the largest error seen as a fraction of that tolerance, by call site, and writes
them to that file as JSON at the end of the session. The assertions themselves are unchanged.
tools/tolerance_margins.py runs the numerical tiers under several CPU kernels with it."""
import json
import os
import pathlib
import sys

import numpy as np
import numpy.testing
from _pytest import approx as python_api

from tests import numerics

LOG = pathlib.Path(os.environ.get('QUADFLIGHT_TOLERANCE_LOG', 'tolerances.json'))
ROOT = pathlib.Path(__file__).resolve().parent.parent
THIS = pathlib.Path(__file__).resolve()
NUMERICS = pathlib.Path(numerics.__file__).resolve()
WORST: dict[str, float] = {}


def _site() -> str:
    """file:line of the innermost test-suite frame that called the check."""
    frame = sys._getframe(2)
    while frame is not None:
        path = pathlib.Path(frame.f_code.co_filename).resolve()
        if path not in (THIS, NUMERICS) and ROOT / 'tests' in path.parents:
            return f'{path.relative_to(ROOT)}:{frame.f_lineno}'
        frame = frame.f_back
    return '?'


def _record(ratio: float) -> None:
    if np.isnan(ratio):
        return
    site = _site()
    WORST[site] = max(WORST.get(site, 0.0), float(ratio))


def _ratio(error, bound) -> float:
    error, bound = np.broadcast_arrays(np.asarray(error, float), np.asarray(bound, float))
    with np.errstate(divide='ignore', invalid='ignore'):
        ratios = np.where(error == 0, 0.0, error / bound)
    ratios = ratios[~np.isnan(ratios)]
    return float(ratios.max()) if ratios.size else 0.0


_assert_allclose = numpy.testing.assert_allclose


def assert_allclose(actual, desired, rtol=1e-7, atol=0, *args, **kwargs):
    try:
        a = np.asarray(actual, dtype=np.float64)
        d = np.asarray(desired, dtype=np.float64)
        _record(_ratio(np.abs(a - d), atol + rtol * np.abs(d)))
    except (TypeError, ValueError):
        pass
    return _assert_allclose(actual, desired, rtol, atol, *args, **kwargs)


_approx_equal = python_api.ApproxScalar.__eq__


def approx_equal(self, actual):
    try:
        tolerance = float(self.tolerance)
        error = abs(float(actual) - float(self.expected))
        _record(error / tolerance if tolerance > 0 else (0.0 if error == 0 else np.inf))
    except (TypeError, ValueError, OverflowError):
        pass
    return _approx_equal(self, actual)


_assert_within = numerics.assert_within


def assert_within(error, bound, what):
    _record(_ratio(error, bound))
    return _assert_within(error, bound, what)


def pytest_configure(config):
    numpy.testing.assert_allclose = assert_allclose
    np.testing.assert_allclose = assert_allclose
    python_api.ApproxScalar.__eq__ = approx_equal
    numerics.assert_within = assert_within


def pytest_sessionfinish(session, exitstatus):
    LOG.write_text(json.dumps(dict(platform=numerics.platform_description(), worst=WORST),
                              indent=1, sort_keys=True) + '\n')
