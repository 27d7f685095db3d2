"""Pressure parsing at the CLI edge."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from modaltool.errors import ParameterError
from modaltool.units import format_pressure, parse_pressure, same_pressure


@pytest.mark.parametrize("text, pa", [("0.6MPa", 6e5), ("600kPa", 6e5), ("6bar", 6e5), ("0", 0.0), ("0 MPa", 0.0), ("600000Pa", 6e5)])
def test_parse(text, pa):
    assert parse_pressure(text) == pytest.approx(pa)


def test_psi_is_the_same_condition():
    assert same_pressure(parse_pressure("87psi"), 6e5)
    assert not same_pressure(5e5, 6e5)


@pytest.mark.parametrize("text, match", [("0.6", "no unit"), ("0.6MPA2", "not a number"), ("3atm", "unknown unit"), ("-1bar", ">= 0")])
def test_refused(text, match):
    with pytest.raises(ParameterError, match=match):
        parse_pressure(text)


@given(st.floats(0, 1e8, allow_nan=False))
def test_format_parse_round_trip(pa):
    assert same_pressure(parse_pressure(format_pressure(pa)), pa)
