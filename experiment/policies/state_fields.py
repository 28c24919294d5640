"""Checks for the fields of a stored policy state (`Policy.state_dict()` read back).

A state comes from JSON (a database row, a file, another lab), so every field is checked for type,
length and range before a policy is rebuilt from it. Each check raises `ValueError` whose message
starts with the field's dotted path, e.g. ``state.counts[3]: ...``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any


def require_keys(path: str, mapping: Any, keys: Sequence[str]) -> Mapping[str, Any]:
    """`mapping` must be a mapping holding every one of `keys`; returns it."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{path}: expected an object, got {type(mapping).__name__}")
    for key in keys:
        if key not in mapping:
            raise ValueError(f"{path}.{key}: missing")
    return mapping


def integer(path: str, value: Any, *, low: int, high: int | None = None) -> int:
    """A JSON integer in [low, high] (bools and floats are rejected)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{path}: expected an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        bounds = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{path}: must be {bounds}, got {value}")
    return int(value)


def number(path: str, value: Any, *, low: float, high: float, tol: float = 1e-9) -> float:
    """A finite JSON number in [low − tol, high + tol] (ints accepted, bools rejected)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{path}: expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{path}: must be finite, got {x}")
    if not low - tol <= x <= high + tol:
        raise ValueError(f"{path}: must lie in [{low}, {high}], got {x}")
    return x


def sequence(path: str, value: Any, length: int | None = None) -> Sequence[Any]:
    """A JSON array (list or tuple), of exactly `length` entries when given."""
    if not isinstance(value, list | tuple):
        raise ValueError(f"{path}: expected a list, got {type(value).__name__}")
    if length is not None and len(value) != length:
        raise ValueError(f"{path}: expected {length} entries, got {len(value)}")
    return value


def integer_list(path: str, value: Any, length: int, *, low: int = 0) -> list[int]:
    """A list of `length` integers, each >= `low`."""
    items = sequence(path, value, length)
    return [integer(f"{path}[{i}]", x, low=low) for i, x in enumerate(items)]


def number_list(
    path: str, value: Any, length: int, *, low: float, high: float, tol: float = 1e-9
) -> list[float]:
    """A list of `length` finite numbers in [low, high] (within `tol`)."""
    items = sequence(path, value, length)
    return [number(f"{path}[{i}]", x, low=low, high=high, tol=tol) for i, x in enumerate(items)]


def permutation(path: str, value: Any, n: int) -> list[int]:
    """A permutation of 0..n−1."""
    order = integer_list(path, value, n)
    if sorted(order) != list(range(n)):
        raise ValueError(f"{path}: must be a permutation of 0..{n - 1}")
    return order
