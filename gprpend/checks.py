"""Input checks shared by the whole package.

Every public function validates its arguments with these helpers *before* any numerics run, so a
user sees a ``ValueError``/``TypeError`` that names the argument and the problem, never a numpy or
LAPACK traceback.
"""

from __future__ import annotations

import numbers

import numpy as np


def as_float_array(name: str, value, ndim: int | None = None, min_len: int = 0) -> np.ndarray:
    """Return ``value`` as a float64 array, checking it is numeric, finite and of ``ndim`` dims.

    Raises ``TypeError`` for non-numeric input and ``ValueError`` for wrong dimensions, too few
    rows, or NaN/inf (naming the first bad row).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric array-like, got {type(value).__name__}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if arr.ndim >= 1 and arr.shape[0] < min_len:
        raise ValueError(f"{name} needs at least {min_len} rows, got {arr.shape[0]}")
    check_finite(name, arr)
    return arr


def check_finite(name: str, arr: np.ndarray) -> None:
    """Raise ``ValueError`` naming the first row of ``arr`` that holds NaN or inf."""
    if arr.size and not np.all(np.isfinite(arr)):
        bad = ~np.isfinite(arr)
        if arr.ndim == 0:
            raise ValueError(f"{name} must be finite, got {arr}")
        row = int(np.argmax(bad.reshape(arr.shape[0], -1).any(axis=1)))
        raise ValueError(f"{name} must be finite: row {row} is {arr[row]}")


def as_matrix(name: str, value, n_cols: int | None = None, min_rows: int = 1) -> np.ndarray:
    """Return ``value`` as a 2-D float array (a 1-D input becomes one column)."""
    arr = as_float_array(name, value)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D, got shape {arr.shape}")
    if arr.shape[0] < min_rows:
        raise ValueError(f"{name} needs at least {min_rows} rows, got {arr.shape[0]}")
    if n_cols is not None and arr.shape[1] != n_cols:
        raise ValueError(f"{name} must have {n_cols} columns, got {arr.shape[1]}")
    return arr


def positive(name: str, value, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, checking that it is a finite number > 0 (or >= 0)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {bound}, got {value}")
    return value


def finite(name: str, value) -> float:
    """Return ``value`` as a float, checking that it is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def rng_from(seed, name: str = "seed") -> np.random.Generator:
    """Return a ``numpy.random.Generator`` from a seed (an integer >= 0), a Generator, or None
    (fresh entropy). Anything else gets an error that names ``name``: a TypeError for a float, a
    bool or text, a ValueError for a negative integer (numpy's own message would not say which)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, numbers.Integral) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"{name} must be None, an integer >= 0 or a numpy Generator, got {seed}")
        return np.random.default_rng(int(seed))
    raise TypeError(f"{name} must be None, an int or a numpy Generator, got {type(seed).__name__}")


def integer(name: str, value, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int, checking that it is a whole number (not a bool) in [minimum, maximum].

    A float that holds a whole number (``500.0``, from ``duration * rate``) is accepted; ``2.5``,
    ``None``, ``"3"`` and ``True`` get an error that names ``name``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if not isinstance(value, numbers.Integral):
        if not (np.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {value}")
    return value


def pair(name: str, value, increasing: bool = True, allow_equal: bool = False) -> tuple[float, float]:
    """Return ``value`` as a ``(low, high)`` pair of finite floats.

    ``increasing`` checks ``low < high`` (``low <= high`` with ``allow_equal``); a pair given as a
    single number or as three numbers gets a TypeError that names ``name``.
    """
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a (low, high) pair of numbers, got {value!r}")
    try:
        lo, hi = value
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a (low, high) pair of numbers, got {value!r}") from exc
    lo, hi = finite(f"{name}[0]", lo), finite(f"{name}[1]", hi)
    if increasing and not (lo < hi or (allow_equal and lo == hi)):
        relation = "<=" if allow_equal else "<"
        raise ValueError(f"{name} must have low {relation} high, got {value!r}")
    return lo, hi


def choice(name: str, value, options) -> object:
    """Return ``value`` if it is one of ``options``; otherwise a ValueError that lists them."""
    options = tuple(options)
    try:
        ok = value in options
    except TypeError:  # an unhashable or incomparable value
        ok = False
    if not ok or isinstance(value, bool) != any(isinstance(o, bool) for o in options if o == value):
        shown = ", ".join(repr(o) for o in options)
        raise ValueError(f"{name} must be one of {shown}; got {value!r}")
    return value


def feature_names(name: str, value, allowed, min_len: int = 1) -> tuple[str, ...]:
    """Return ``value`` as a tuple of distinct names, each one of ``allowed`` (order kept).

    A single allowed name (``"qd"``) means that one name; any other string is refused, never read
    letter by letter.
    """
    allowed = tuple(allowed)
    if isinstance(value, str):
        if value not in allowed:
            raise ValueError(f"{name}: unknown name {value!r}; choose from {allowed!r}")
        value = (value,)
    try:
        names = tuple(value)
    except TypeError as exc:
        raise TypeError(f"{name} must be a sequence of names from {allowed!r}, got {value!r}") from exc
    if len(names) < min_len:
        raise ValueError(f"{name} needs at least {min_len} name(s) from {allowed!r}, got {names!r}")
    for n in names:
        if n not in allowed:
            raise ValueError(f"{name}: unknown name {n!r}; choose from {allowed!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"{name} repeats a name: {names!r}")
    return names


def real_array(name: str, value) -> np.ndarray:
    """Return ``value`` as an array, refusing complex numbers, text and None (``TypeError`` naming ``name``).

    ``np.asarray(z, dtype=float)`` would drop an imaginary part with only a warning, read the
    text ``"1"`` as 1.0 and None as NaN; call this before :func:`as_float_array` where such input
    could arrive.
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise TypeError(f"{name} must be numeric array-like, got {type(value).__name__}") from exc
    if value is None or arr.dtype.kind in "USV":
        raise TypeError(f"{name} must be numeric array-like, got {type(value).__name__} of dtype {arr.dtype}")
    if np.iscomplexobj(arr) or (arr.dtype == object and any(isinstance(v, complex) for v in arr.flat)):
        raise TypeError(f"{name} must be real, got complex numbers")
    return arr


def seed(name: str, value):
    """Return ``value`` if it is a valid seed: None, an integer >= 0 or a numpy Generator.

    The same checks as :func:`rng_from`, without making a Generator.
    """
    rng_from(value, name)
    return value
