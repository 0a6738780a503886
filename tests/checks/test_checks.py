"""The shared input checks: one wording, bools never numbers, numpy scalars numbers."""

import math

import numpy as np
import pytest

import checks


@pytest.mark.parametrize("value", [True, False, np.True_, "1", None, math.nan, math.inf])
def test_a_number_is_finite_and_not_a_bool(value):
    with pytest.raises(ValueError, match=r"x=.*: expected a finite number$"):
        checks.number("x", value)


@pytest.mark.parametrize("value", [0, 2.5, np.float32(1.5), np.int64(3)])
def test_numbers_and_numpy_scalars_are_returned_as_float(value):
    assert checks.number("x", value) == float(value)
    assert isinstance(checks.number("x", value), float)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: checks.number("a", 2.0, 0.0, 1.0), r"a=2.0: expected a finite number in \[0, 1\]"),
        (
            lambda: checks.number("a", 0.0, 0.0, 1.0, low_open=True),
            r"a=0.0: expected a finite number in \(0, 1\]",
        ),
        (lambda: checks.positive("a", -1), r"a=-1: expected a finite number > 0"),
        (lambda: checks.positive("a", 5, 3.0), r"a=5: expected a finite number in \(0, 3\]"),
        (
            lambda: checks.positive("a", "x", none=True),
            r"a='x': expected None or a finite number > 0",
        ),
        (lambda: checks.number("a", -1, 0.0), r"a=-1: expected a finite number >= 0"),
        (lambda: checks.integer("n", 0, 1), r"n=0: expected an int >= 1"),
        (lambda: checks.integer("n", True, 0), r"n=True: expected an int >= 0"),
        (lambda: checks.integer("n", 2.0, 1), r"n=2.0: expected an int >= 1"),
        (lambda: checks.integer("n", 11, 2, 10), r"n=11: expected an int in \[2, 10\]"),
        (lambda: checks.flag("f", 1), r"f=1: expected True or False"),
        (
            lambda: checks.choice("c", "z", ("a", "b")),
            r"c='z' is not valid; expected one of \['a', 'b'\]",
        ),
    ],
)
def test_a_bad_value_gets_one_line_naming_it_and_what_was_expected(call, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        call()


def test_good_values_pass_through():
    assert checks.integer("n", np.int32(4), 1) == 4
    assert checks.positive("a", None, none=True) is None
    assert checks.flag("f", False) is False
    assert checks.choice("c", "b", ["a", "b"]) == "b"
