"""Units: pint-parsed quantities in SI with exact rational dimensions (equiv_bench.similitude.units)."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equiv_bench.errors import InputError
from equiv_bench.similitude.units import (
    ACCELERATION,
    BASE_DIMENSIONS,
    DIMENSIONLESS,
    INERTIA,
    LENGTH,
    MASS,
    TORQUE,
    Dimension,
    format_si,
    parse_quantity,
)

MODULUS = Dimension.of(M=1, L=-1, T=-2)
AREA_MOMENT = Dimension.of(L=4)


@pytest.mark.parametrize(
    ("text", "value", "dimension"),
    [
        ("0.72 kg*cm^2", 7.2e-5, INERTIA),
        ("69 GPa", 69e9, MODULUS),
        ("1.64 m/s^2", 1.64, ACCELERATION),
        ("88.1 cm^4", 88.1e-8, AREA_MOMENT),
        ("5 N*m/rad", 5.0, TORQUE),
        ("1.0 N*m*s/rad", 1.0, Dimension.of(M=1, L=2, T=-1)),
        ("2700 kg/m^3", 2700.0, Dimension.of(M=1, L=-3)),
        ("(1 cm)**4 / 12", 1e-8 / 12, AREA_MOMENT),
        ("60 kg", 60.0, MASS),
        ("1.38 m", 1.38, LENGTH),
        ("12.1 GPa", 12.1e9, MODULUS),
    ],
)
def test_parse_quantity_si_value_and_dimension(text, value, dimension):
    """A unit string parses to its SI value (rel 1e-12: pint's prefix conversion may round the last bit) and exact dimension."""
    q = parse_quantity(text)
    assert q.value == pytest.approx(value, rel=1e-12)
    assert q.dimension == dimension
    assert q.text == text


def test_parse_quantity_paper_inertia_exact_dimension_string():
    """'0.72 kg*cm^2' is 7.2e-05 kg m^2 (rel 1e-12, prefix rounding) and its dimension prints as 'M L^2' exactly."""
    q = parse_quantity("0.72 kg*cm^2")
    assert q.value == pytest.approx(7.2e-5, rel=1e-12)
    assert str(q.dimension) == "M L^2"


@pytest.mark.parametrize("text", [3, 2.5, "2.5", "1e-3", "7", "2 rad", "1 deg"])
def test_bare_numbers_and_angles_are_dimensionless(text):
    """Bare numbers (YAML ints, floats or strings) and angles carry no dimension (exact comparison of Fractions)."""
    q = parse_quantity(text)
    assert q.dimension == DIMENSIONLESS
    assert q.dimension.dimensionless


@pytest.mark.parametrize(("text", "value"), [(3, 3.0), (2.5, 2.5), ("2.5", 2.5), ("1 deg", math.pi / 180)])
def test_bare_number_values(text, value):
    """Bare numbers keep their value and degrees become radians (rel 1e-15: one float multiplication at most)."""
    assert parse_quantity(text).value == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize(
    "text",
    ["M L^2", "M L^-1 T^-2", "L T^-2", "T^-1", "1", "M^1/2 L^-3/2", "A Theta^-2", "M L^2 T^-3 A^-1", "L^4"],
)
def test_dimension_parse_str_round_trip(text):
    """Dimension.parse and str are inverse on the written form (exact: Fractions and strings)."""
    d = Dimension.parse(text)
    assert str(d) == text
    assert Dimension.parse(str(d)) == d


@given(st.lists(st.fractions(min_value=-6, max_value=6, max_denominator=6), min_size=5, max_size=5))
@settings(deadline=None, max_examples=100)
def test_dimension_round_trip_random(exps):
    """Any rational exponents survive str -> parse exactly (Fraction equality, no tolerance)."""
    d = Dimension(tuple(exps))
    assert Dimension.parse(str(d)) == d
    assert all(isinstance(e, Fraction) for e in Dimension.parse(str(d)).exponents)


def test_dimension_algebra():
    """Products, quotients and powers of dimensions add, subtract and scale exponents exactly."""
    assert MASS * LENGTH**2 == INERTIA
    assert TORQUE / INERTIA == Dimension.of(T=-2)
    assert (LENGTH ** Fraction(1, 2)).exponents[1] == Fraction(1, 2)
    assert Dimension.of(M="1/2").exponents[0] == Fraction(1, 2)
    assert len(BASE_DIMENSIONS) == len(DIMENSIONLESS.exponents) == 5


@pytest.mark.parametrize("text", ["M L^2 X", "Q", "kg"])
def test_dimension_parse_rejects_unknown_names(text):
    """Dimension.parse refuses names that are not M, L, T, A, Theta."""
    with pytest.raises(ValueError, match="unknown dimension"):
        Dimension.parse(text)


@pytest.mark.parametrize(
    ("value", "dimension"),
    [
        (7.2e-5, INERTIA),
        (0.20457818181818188, INERTIA),
        (4.638266971290014, Dimension.of(T=-1)),
        (12.1e9, MODULUS),
        (1 / 3, ACCELERATION),
        (0.1, Dimension.of(M="1/2", L="-3/2")),
        (6.02e23, Dimension.of(A=1, Theta=-2)),
        (5e-324, LENGTH),
        (1.7976931348623157e308, MASS),
        (0.0, TORQUE),
        (42.0, DIMENSIONLESS),
    ],
)
def test_format_si_reparses_exactly(value, dimension):
    """format_si writes SI base units and repr digits, so parsing it back gives the same float bit for bit (==)."""
    text = format_si(value, dimension)
    q = parse_quantity(text, bounded=False)  # every float, beyond the bounds of physical input
    assert q.value == value
    assert q.dimension == dimension


@given(
    st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False),
    st.lists(st.integers(min_value=-4, max_value=4), min_size=5, max_size=5),
)
@settings(deadline=None, max_examples=100)
def test_format_si_reparses_exactly_random(value, exps):
    """Random SI values and integer dimensions re-parse exactly (==): SI base units convert with factor 1."""
    d = Dimension(tuple(Fraction(e) for e in exps))
    q = parse_quantity(format_si(value, d), bounded=False)
    assert q.value == value
    assert q.dimension == d


@pytest.mark.parametrize(
    "text",
    ["60 kgg", "", "60 kg)", "60 kg**", "1e999 kg", "nan kg", "-inf m", "1/0", "60 mol", "60 cd", [60, 1], None, True, {"a": 1}],
)
def test_parse_quantity_rejects_bad_text_with_input_error(text):
    """Malformed, non-finite or non-mechanical quantities raise InputError (never a pint/tokenize traceback)."""
    with pytest.raises(InputError) as info:
        parse_quantity(text, file="f.yaml", key="parameters.m1")
    message = str(info.value)
    assert message.startswith("f.yaml: parameters.m1: got ")
    assert "\n" not in message


@pytest.mark.parametrize("text", ["60 kg 3", "60 kg, 3", "60 kg; 3", "kg", "60 kg 3/s"])
def test_what_pint_would_silently_multiply_is_an_error(text: str) -> None:
    """pint reads '60 kg 3' as 180 kg and 'kg' as 1 kg; a typo must not become a wrong value."""
    with pytest.raises(InputError, match=r"expected (one|a) number with a unit"):
        parse_quantity(text, file="f.yaml", key="parameters.m1")


def test_compound_units_are_named_as_people_write_them() -> None:
    """identify printed viscous friction as kg*m^2*s^-1 and Coulomb friction as kg*m^2*s^-2 (the files wrote N*m*s, N*m)."""
    from equiv_bench.similitude.parameters import VISCOUS_FRICTION
    from equiv_bench.similitude.units import INERTIA, TORQUE, parse_quantity, unit_name

    assert (unit_name(VISCOUS_FRICTION), unit_name(TORQUE), unit_name(INERTIA)) == ("N*m*s", "N*m", "kg*m^2")
    for d in (VISCOUS_FRICTION, TORQUE, INERTIA):
        assert parse_quantity(f"1 {unit_name(d)}").dimension == d  # the name reads back as the same dimension
