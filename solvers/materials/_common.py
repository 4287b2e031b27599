"""Helpers shared by the material modules: parameter checks and small 3x3 numba kernels.

The numba functions here work on fixed-size ``(3, 3)`` float64 arrays (or views of them)
and never allocate; they are called from inside the materials' ``prange`` loops.
"""

import math
from numbers import Real

import numpy as np
from numba import njit

__all__ = ["check_arrays", "checked_count", "checked_real", "det3", "inv3", "sym_eig3"]


def checked_real(name, value, *, low=None, high=None, low_open=True, high_open=True, finite=True, unit=""):
    """Return ``float(value)`` after checking it is a finite real number in a range.

    Parameters
    ----------
    name : str
        Field name, used in the error message.
    value : float
        The value to check.
    low, high : float, optional
        Bounds (``None``: unbounded on that side).
    low_open, high_open : bool
        Whether the bounds are excluded (``True``) or included.
    finite : bool
        Whether ``inf`` is refused.
    unit : str
        Unit for the message (``"Pa"``, ``"kg/m^3"``).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Naming the field and the value, when it is not a real number, is NaN, or is out of
        range.

    Examples
    --------
    >>> checked_real("density", 1900, low=0.0, unit="kg/m^3")
    1900.0
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    unit_s = f" {unit}" if unit else ""
    if math.isnan(v):
        raise ValueError(f"{name} must not be NaN, got {value!r}")
    if finite and math.isinf(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (v < low or (low_open and v == low)):
        op = ">" if low_open else ">="
        raise ValueError(f"{name} must be {op} {low}{unit_s}, got {value!r}")
    if high is not None and (v > high or (high_open and v == high)):
        op = "<" if high_open else "<="
        raise ValueError(f"{name} must be {op} {high}{unit_s}, got {value!r}")
    return v


def shear_and_lame(young_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """Isotropic elastic constants from E and nu: ``(mu, lambda)``, Pa.

    mu = E / (2 (1 + nu)), lambda = E nu / ((1 + nu)(1 - 2 nu)).

    >>> shear_and_lame(2.6, 0.3)
    (1.0, 1.5)
    """
    nu = poisson_ratio
    return (young_modulus / (2.0 * (1.0 + nu)),
            young_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)))


def checked_count(n):
    """Return ``int(n)`` after checking it is a non-negative integer (a point count).

    Raises
    ------
    ValueError
        Naming ``n`` and the value.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    return int(n)


@njit(cache=True, inline="always")
def det3(a):
    """Determinant of a ``(3, 3)`` array."""
    return (
        a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
        - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
        + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
    )


@njit(cache=True)
def inv3(a, out):
    """Write the inverse of the ``(3, 3)`` array ``a`` into ``out``; return ``det(a)``.

    The caller guarantees ``det(a) != 0``.
    """
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    d = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    r = 1.0 / d
    out[0, 0] = c00 * r
    out[1, 0] = c01 * r
    out[2, 0] = c02 * r
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * r
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * r
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * r
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * r
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * r
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * r
    return d


@njit(cache=True)
def sym_eig3(a, w, v):
    """Eigen-decomposition of a symmetric ``(3, 3)`` array by cyclic Jacobi rotations.

    Parameters
    ----------
    a : (3, 3) float64
        Symmetric matrix; overwritten (ends diagonal).
    w : (3,) float64
        OUT: eigenvalues (unsorted).
    v : (3, 3) float64
        OUT: orthonormal eigenvectors as columns, ``a_in = v @ diag(w) @ v.T``.

    Notes
    -----
    Jacobi rotations keep ``v`` orthogonal to rounding and give eigenvalues to full
    relative precision for the positive definite matrices used here (``b_e``); repeated
    eigenvalues need no special case.
    """
    for r in range(3):
        for c in range(3):
            v[r, c] = 1.0 if r == c else 0.0
    for _sweep in range(30):
        off = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
        diag = a[0, 0] * a[0, 0] + a[1, 1] * a[1, 1] + a[2, 2] * a[2, 2]
        if off <= 1e-36 * diag or off == 0.0:
            break
        for pair in range(3):
            if pair == 0:
                p, q = 0, 1
            elif pair == 1:
                p, q = 0, 2
            else:
                p, q = 1, 2
            apq = a[p, q]
            if apq == 0.0:
                continue
            theta = (a[q, q] - a[p, p]) / (2.0 * apq)
            if abs(theta) > 1e150:
                t = 0.5 / theta
            else:
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            for k in range(3):
                akp = a[k, p]
                akq = a[k, q]
                a[k, p] = c * akp - s * akq
                a[k, q] = s * akp + c * akq
            for k in range(3):
                apk = a[p, k]
                aqk = a[q, k]
                a[p, k] = c * apk - s * aqk
                a[q, k] = s * apk + c * aqk
            for k in range(3):
                vkp = v[k, p]
                vkq = v[k, q]
                v[k, p] = c * vkp - s * vkq
                v[k, q] = s * vkp + c * vkq
            a[p, q] = 0.0
            a[q, p] = 0.0
    for k in range(3):
        w[k] = a[k, k]


def check_arrays(F, state, params, scale, sigma, status, state_size):
    """Check the arrays passed to a material's ``stress_all`` (optional, Python level).

    Kernels assume valid input; orchestration code may call this once per run.

    Raises
    ------
    ValueError
        Naming the array whose shape or dtype is wrong.
    """
    n = F.shape[0] if getattr(F, "ndim", 0) == 3 else -1
    expected = {
        "F": (F, (n, 3, 3), np.float64),
        "state": (state, (n, state_size), np.float64),
        "scale": (scale, (n,), np.float64),
        "sigma": (sigma, (n, 3, 3), np.float64),
        "status": (status, (n,), np.int8),
    }
    if n < 0:
        raise ValueError(f"F must have shape (n, 3, 3), got {getattr(F, 'shape', None)}")
    for name, (arr, shape, dtype) in expected.items():
        if not isinstance(arr, np.ndarray) or arr.shape != shape or arr.dtype != dtype:
            got = (getattr(arr, "shape", None), getattr(arr, "dtype", None))
            raise ValueError(f"{name} must be {np.dtype(dtype).name} with shape {shape}, got {got}")
    if not isinstance(params, np.ndarray) or params.ndim != 1 or params.dtype != np.float64:
        raise ValueError(f"params must be a 1-D float64 array from Params.packed(), got {params!r}")
