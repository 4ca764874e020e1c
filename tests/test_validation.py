"""The shared input checks: what each accepts, and the one message style of what it rejects."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from cilia_envs.validation import (
    bin_spec,
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_real,
    fail,
    finite_1d,
    increasing,
    is_finite_real,
    same_size,
    value_range,
)

#: "<name> must be <allowed>, got <value>": the one message style.
STYLE = re.compile(r"^\S.* must be .+, got .+$")


def test_fail_writes_the_one_style():
    with pytest.raises(ValueError, match=r"^dt must be > 0, got -1$"):
        fail("dt", "> 0", -1)
    with pytest.raises(ValueError, match=r"^x must be 1D, got an array of shape \(2, 2\)$"):
        fail("x", "1D", got="an array of shape (2, 2)")


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (1, True),
        (2.5, True),
        (np.float32(1.5), True),
        (np.int64(3), True),
        (np.array(2.0), True),
        (True, False),
        (math.nan, False),
        (-math.inf, False),
        ("1", False),
        (None, False),
        (np.array([1.0]), False),
        (1 + 0j, False),
    ],
)
def test_is_finite_real(value, expected):
    assert is_finite_real(value) is expected


@pytest.mark.parametrize(
    ("kwargs", "value", "allowed"),
    [
        ({"above": 0.0}, 0.0, "a finite number > 0"),
        ({"at_least": 0.0}, -1e-12, "a finite number >= 0"),
        ({"below": 1.0}, 1.0, "a finite number < 1"),
        ({"at_most": 2.0}, 2.5, "a finite number <= 2"),
        ({"above": 0.0, "below": 1.0}, 1.0, "a finite number > 0 and < 1"),
        ({}, math.inf, "a finite number"),
        ({"at_least": 0.0}, True, "a finite number >= 0"),
    ],
)
def test_check_real_names_the_range_and_the_value(kwargs, value, allowed):
    with pytest.raises(ValueError, match=r"^x must be ") as info:
        check_real("x", value, **kwargs)
    assert str(info.value) == f"x must be {allowed}, got {value!r}"
    assert STYLE.match(str(info.value))


def test_check_real_accepts_the_bounds_it_states_and_returns_a_float():
    assert check_real("x", 0, at_least=0.0) == 0.0
    assert check_real("x", 2, at_most=2.0) == 2.0
    assert type(check_real("x", np.float32(0.5), above=0.0, below=1.0)) is float
    assert check_positive("x", 0.0, allow_zero=True) == 0.0
    with pytest.raises(ValueError, match="> 0"):
        check_positive("x", 0.0)


def test_check_int_choice_and_bool():
    assert check_int("n", np.int64(3), at_least=3) == 3
    for bad in (2, 3.0, True):
        with pytest.raises(ValueError, match=rf"^n must be an integer >= 3, got {bad!r}$"):
            check_int("n", bad, at_least=3)
    assert check_choice("scheme", "heun", ("euler", "heun")) == "heun"
    with pytest.raises(ValueError, match=r"^scheme must be one of 'euler', 'heun', got 'rk4'$"):
        check_choice("scheme", "rk4", ("euler", "heun"))
    assert check_bool("walls", np.bool_(True)) is True
    with pytest.raises(ValueError, match=r"^walls must be True or False, got 1$"):
        check_bool("walls", 1)


def test_array_checks():
    assert finite_1d("v", [1, 2]).dtype == np.float64
    with pytest.raises(ValueError, match=r"^v must be 1D, got an array of shape \(1, 2\)$"):
        finite_1d("v", [[1, 2]])
    with pytest.raises(ValueError, match=r"^v must be at least 3 samples long, got 2 samples$"):
        finite_1d("v", [1, 2], min_size=3)
    with pytest.raises(ValueError, match=r"first at index 1$"):
        finite_1d("v", [1.0, math.nan, math.inf])
    with pytest.raises(ValueError, match=r"a: 2, b: 3$"):
        same_size(a=np.zeros(2), b=np.zeros(3))
    with pytest.raises(ValueError, match=r"^t must be strictly increasing, got t\[2\] = 1.0 after"):
        increasing("t", np.array([0.0, 1.0, 1.0]))
    assert value_range((0, 1)) == (0.0, 1.0)
    with pytest.raises(ValueError, match=r"^range must be finite with low < high"):
        value_range((1, 0))
    assert bin_spec(10) == 10
    with pytest.raises(ValueError, match=r"^bins must be a positive integer"):
        bin_spec(0)
