"""``skinbake.errors``: the range check behind the commands' option errors."""

from __future__ import annotations

import math

import pytest

from skinbake.errors import ParameterError, check_number


@pytest.mark.parametrize("value, kwargs, expected", [
    (0, {"minimum": 1, "integer": True}, "--x: expected an integer >= 1, got 0"),
    (4, {"minimum": 8, "maximum": 8192, "integer": True, "unit": "texels"},
     "--x: expected an integer 8..8192 texels, got 4"),
    (0.0, {"above": 0, "below": 180, "unit": "degrees"}, "--x: expected a finite number in (0, 180) degrees, got 0.0"),
    (2.0, {"above": 0, "maximum": 1}, "--x: expected a finite number in (0, 1], got 2.0"),
    (math.nan, {"minimum": 0}, "--x: expected a finite number >= 0, got nan"),
    (math.inf, {}, "--x: expected a finite number, got inf"),
    (-math.inf, {"unit": "mm"}, "--x: expected a finite number (mm), got -inf"),
    (1.5, {"integer": True}, "--x: expected an integer, got 1.5"),
    (True, {"integer": True}, "--x: expected an integer, got True"),
    (5, {"below": 5}, "--x: expected a finite number < 5, got 5"),
])
def test_out_of_range_names_the_option_and_the_range(value, kwargs, expected):
    with pytest.raises(ParameterError) as err:
        check_number("--x", value, **kwargs)
    assert str(err.value) == expected


def test_in_range_values_are_returned():
    assert check_number("--x", 1, minimum=1, integer=True) == 1
    assert check_number("--x", 0.5, above=0, below=1) == 0.5
    assert check_number("--x", -3.0) == -3.0


def test_an_option_out_of_range_is_a_usage_error_and_a_key_a_parameter_error():
    """Bad usage exits 2 as argparse's own errors do; a config key's value is bad input (exit 1)."""
    from skinbake.errors import ParameterError, UsageError, check_choice, check_number

    with pytest.raises(UsageError) as opt:
        check_number("--repeat", 0, minimum=1, integer=True)
    with pytest.raises(ParameterError) as key:
        check_number("lut.size", 0, minimum=1, integer=True)
    assert opt.value.exit_code == 2 and not isinstance(key.value, UsageError) and key.value.exit_code == 1
    with pytest.raises(UsageError):
        check_choice("--scheme", "bad", ["loop"])
    with pytest.raises(ParameterError) as key:
        check_choice("quality", "bad", ["default"])
    assert key.value.exit_code == 1


def test_located_carries_the_file_and_key_of_an_error():
    from skinbake.errors import ConfigError, located

    assert located(ConfigError("x: key 'a.b': bad", file="x", key="a.b")) == {"file": "x", "key": "a.b"}
    assert located(ConfigError("x: not TOML", file="x")) == {"file": "x"}
    assert located(ValueError("x")) == {} and located(None) == {}
