"""Property checks whose failure tells a student what to fix: the property, the worst
point, the error found and the tolerance."""
from __future__ import annotations

import numpy as np

__all__ = ["PropertyFailure", "check_close", "check_all", "check_finite", "check_shape", "call"]


class PropertyFailure(AssertionError):
    """A lecture property does not hold within its tolerance."""


def _fmt(x, digits=6):
    x = np.asarray(x)
    if x.ndim == 0:
        return f"{float(x):.{digits}g}"
    return np.array2string(x, precision=digits, separator=", ", max_line_width=200, threshold=12)


def _digits(actual, expected):
    """Enough significant digits to show where ``actual`` and ``expected`` differ (6 to 17):
    a result off by 1e-9 must not print as equal to the expected value."""
    scale = float(np.max(np.abs(expected), initial=0.0))
    error = float(np.max(np.abs(np.asarray(actual) - np.asarray(expected)), initial=0.0))
    if error == 0 or not np.isfinite(error) or scale == 0 or not np.isfinite(scale):
        return 6
    return int(min(17, max(6, np.ceil(-np.log10(error / scale)) + 2)))


def _dtype_note(actual):
    """A note when a result is not float64 (float32 arithmetic loses the tolerance)."""
    dtype = getattr(actual, "dtype", None)
    if dtype is not None and dtype.kind == "f" and dtype != np.float64:
        return f" (your result has dtype {dtype}, not float64)"
    return ""


def check_shape(name, A, shape):
    """Fail unless ``A`` is an ndarray of the given shape (None = any length)."""
    if not isinstance(A, np.ndarray):
        raise PropertyFailure(f"{name}: expected a numpy array, got {type(A).__name__}")
    ok = A.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, A.shape))
    if not ok:
        raise PropertyFailure(f"{name}: expected shape {tuple(shape)}, got {A.shape}")


def check_finite(name, A, points=None):
    """Fail on NaN or infinity, naming the first bad row (and its query point)."""
    A = np.asarray(A, dtype=float)
    bad = ~np.isfinite(A.reshape(len(A), -1)).all(axis=1) if A.ndim else ~np.isfinite(A)
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        where = f" at point {_fmt(points[row])}" if points is not None else f" at row {row}"
        raise PropertyFailure(f"{name}: {int(np.sum(bad))} row(s) hold NaN or infinity, first{where}")


def check_close(prop, actual, expected, tol, points=None, hint=""):
    """Fail unless max |actual - expected| <= tol (row-wise worst reported).

    Parameters
    ----------
    prop : str
        The property, in words ("partition of unity: sum_i lambda_i = 1").
    actual, expected : array_like (n, ...) or broadcastable
    tol : float
        Absolute tolerance.
    points : (n, 3) array, optional
        Query points, to name the worst one.
    """
    note = _dtype_note(actual)
    actual = np.asarray(actual, dtype=float)
    expected = np.broadcast_to(np.asarray(expected, dtype=float), actual.shape)
    check_finite(prop, actual, points)
    err = np.abs(actual - expected)
    per_row = err.reshape(len(err), -1).max(axis=1) if err.ndim else err.reshape(1)
    worst = int(np.argmax(per_row))
    if per_row[worst] > tol:
        where = f" at point {_fmt(points[worst])}" if points is not None else f" at row {worst}"
        detail = ""
        if actual.ndim:
            digits = _digits(actual[worst], expected[worst])
            detail = f": got {_fmt(actual[worst], digits)}, expected {_fmt(expected[worst], digits)}"
        n_bad = int(np.sum(per_row > tol))
        raise PropertyFailure(f"{prop} fails{where}{detail}; error {per_row[worst]:.3g} > tolerance "
                              f"{tol:.1g} ({n_bad} of {len(per_row)} rows fail){note}"
                              + (f". {hint}" if hint else ""))


def check_all(prop, condition, values=None, points=None, hint=""):
    """Fail unless every row of the boolean ``condition`` holds; name the first bad row."""
    condition = np.asarray(condition)
    per_row = condition.reshape(len(condition), -1).all(axis=1) if condition.ndim else condition.reshape(1)
    if not per_row.all():
        row = int(np.flatnonzero(~per_row)[0])
        where = f" at point {_fmt(points[row])}" if points is not None else f" at row {row}"
        got = f": value {_fmt(np.asarray(values)[row])}" if values is not None else ""
        raise PropertyFailure(f"{prop} fails{where}{got} ({int(np.sum(~per_row))} of {len(per_row)} rows)"
                              + (f". {hint}" if hint else ""))


def call(function, *args, **kwargs):
    """Call a student's function; turn a missing implementation into a clear failure."""
    try:
        return function(*args, **kwargs)
    except NotImplementedError as e:
        raise PropertyFailure(f"not implemented yet: {e}") from None
