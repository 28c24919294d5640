"""Input checks shared by the science code.

Every check raises `ValueError` whose message starts with the argument's name, so that a caller
(a person typing a config, a device sending samples) learns exactly which input was wrong.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray


def finite_scalar(name: str, value: float) -> float:
    """Return `value` as a float; it must be a real, finite number."""
    if isinstance(value, bool | str | bytes):
        raise ValueError(f"{name}: expected a number, got {type(value).__name__} {value!r}")
    try:
        x = float(value)
    except OverflowError:
        raise ValueError(f"{name}: must be finite, got an integer too large for a float") from None
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {x}")
    return x


def positive_scalar(name: str, value: float) -> float:
    """Return `value` as a float; it must be finite and > 0."""
    x = finite_scalar(name, value)
    if x <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {x}")
    return x


def nonnegative_scalar(name: str, value: float) -> float:
    """Return `value` as a float; it must be finite and >= 0."""
    x = finite_scalar(name, value)
    if x < 0.0:
        raise ValueError(f"{name}: must be >= 0, got {x}")
    return x


def unit_interval(name: str, value: float) -> float:
    """Return `value` as a float; it must lie in [0, 1]."""
    x = finite_scalar(name, value)
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"{name}: must lie in [0, 1], got {x}")
    return x


def finite_array(
    name: str,
    value: ArrayLike,
    *,
    shape: Sequence[int | None] | None = None,
    allow_empty: bool = False,
) -> NDArray[np.float64]:
    """Return `value` as a float64 array with every entry finite.

    `shape` gives the expected shape; `None` in it matches any length. The first axis may be
    empty only when `allow_empty` is set.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of numbers") from None
    if shape is not None and not _shape_matches(arr.shape, shape):
        want_txt = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name}: expected shape {want_txt}, got {arr.shape}")
    if arr.size == 0 and not allow_empty:
        raise ValueError(f"{name}: must not be empty")
    if not np.isfinite(arr).all():  # the method: np.all's dispatch costs more than the test
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def timestamps(name: str, value: ArrayLike, *, min_len: int = 1) -> NDArray[np.float64]:
    """Return a 1-D array of finite, strictly increasing times in seconds."""
    t = finite_array(name, value, shape=(None,))
    if t.shape[0] < min_len:
        raise ValueError(f"{name}: needs at least {min_len} samples, got {t.shape[0]}")
    if t.shape[0] > 1 and not np.all(np.diff(t) > 0.0):
        raise ValueError(f"{name}: timestamps must be strictly increasing")
    return t


def read_only(*arrays: object) -> bool:
    """Whether every one of `arrays` is a numpy array that nothing can write: it and every array
    it is a view of are read-only (a view of a writable array, or of another buffer, is not).
    What callers may remember results for, keyed by the arrays' identity."""
    for a in arrays:
        x: object = a
        if not isinstance(x, np.ndarray):
            return False
        while isinstance(x, np.ndarray):
            if x.flags.writeable:
                return False
            x = x.base
        if x is not None:
            return False
    return True


def same_length(name: str, arr: NDArray[np.float64], n: int, against: str) -> None:
    """Check that `arr` has `n` rows, as many as the series named `against`."""
    if arr.shape[0] != n:
        raise ValueError(f"{name}: has {arr.shape[0]} samples but {against} has {n}")


def _shape_matches(got: tuple[int, ...], want: Sequence[int | None]) -> bool:
    if len(got) != len(want):
        return False
    return all(w is None or g == w for g, w in zip(got, want, strict=True))
