"""Fast filling of float64[] message fields from numpy arrays.

rclpy copies a numpy array assigned to a float64[] field element by element (1.6 ms for 10k
values on this project's machines); an array.array of doubles is taken as one buffer (13 us).
"""
import array

import numpy as np


def as_double_array(values) -> array.array:
    """`values` (any array-like of numbers) flattened into an array.array('d')."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).ravel().tobytes())
