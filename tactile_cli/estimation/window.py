"""Sliding windows of the last m points (E7)."""

from __future__ import annotations

import numpy as np

_FLOAT = np.dtype(float)  # numpy's one native float64 dtype (a window in another dtype or byte order is converted)


def push_window(window_m: np.ndarray, point_m: np.ndarray, size: int) -> np.ndarray:
    """Append a point to a sliding window of the last ``size`` points.

    E7: the fits use a sliding window of the last m mapped points per finger (m = 30).

    Parameters
    ----------
    window_m : array_like, shape (n, 2)
        Current window, oldest first; may be empty, shape (0, 2).
    point_m : array_like, shape (2,)
        New point.
    size : int
        Window length, >= 1 (ValueError otherwise: a programming error).

    Returns
    -------
    numpy.ndarray
        A new (min(n + 1, size), 2) array; the inputs are not modified.
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    # E7: a sliding window of the last `size` mapped points (m = 30 in the paper's runs)
    win = window_m
    if not (type(win) is np.ndarray and win.dtype is _FLOAT and win.shape[1:] == (2,)):  # else no conversion needed
        win = np.asarray(window_m, dtype=float).reshape(-1, 2)
    if not (type(point_m) is tuple and len(point_m) == 2):
        point_m = np.asarray(point_m, dtype=float).reshape(2)
    keep = min(win.shape[0], size - 1)
    out = np.empty((keep + 1, 2))
    out[:keep] = win[win.shape[0] - keep:]
    out[keep] = point_m
    return out
