"""experiment.validation.finite_array: what it accepts and refuses, and the one-line errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiment.validation import finite_array


@pytest.mark.parametrize(
    "value",
    [
        0.0,
        [1.0, -2.0, 3.5],
        np.linspace(-1.0, 1.0, 600).reshape(200, 3),
        # finite entries whose sum overflows to infinity are still finite
        [1e308, 1e308, 1e308],
        [-1.7e308, -1.7e308],
        np.full((4, 3, 3), np.finfo(np.float64).max),
    ],
)
def test_finite_values_pass_unchanged(value: object) -> None:
    arr = finite_array("x", value)
    assert arr.dtype == np.float64
    np.testing.assert_array_equal(arr, np.asarray(value, dtype=np.float64))


@pytest.mark.parametrize(
    "value",
    [
        math.nan,
        [1.0, math.nan, 2.0],
        [math.inf],
        [1.0, -math.inf],
        [math.inf, -math.inf],  # the sum is NaN
        [1e308, 1e308, math.nan],  # the sum overflows and a NaN is there too
        [np.finfo(np.float64).max, math.inf],
        np.where(np.eye(3, dtype=bool), math.nan, 1.0),
    ],
)
def test_any_nan_or_infinity_is_refused_by_name(value: object) -> None:
    with pytest.raises(ValueError, match=r"^grip: contains NaN or infinite values$"):
        finite_array("grip", value)


def test_shape_emptiness_and_type_errors_name_the_argument() -> None:
    with pytest.raises(ValueError, match=r"^q: expected shape \(N, 3\), got \(4, 2\)$"):
        finite_array("q", np.zeros((4, 2)), shape=(None, 3))
    with pytest.raises(ValueError, match=r"^q: must not be empty$"):
        finite_array("q", [])
    assert finite_array("q", np.zeros((0, 3)), shape=(None, 3), allow_empty=True).shape == (0, 3)
    with pytest.raises(ValueError, match=r"^q: expected an array of numbers$"):
        finite_array("q", ["a", "b"])
