"""Physical quantities as people write them, parsed by pint into SI and a dimension.

A :class:`Dimension` holds exact rational exponents of the five fundamental
dimensions the paper uses (Sec. V): mass M, length L, time T, current A and
temperature Theta. ``0.72 kg*cm^2`` parses to ``7.2e-05`` with dimension ``M L^2``.
Angles (rad, deg) are dimensionless, as in pint.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from pathlib import Path

from equiv_bench.errors import InputError

# ``pint.compat`` imports dask whenever it is installed (0.07-0.13 s of CPU, a tenth of a short
# command), only to let a Quantity wrap a dask array, which equiv_bench never does. dask is hidden
# while pint is imported (``importlib.util.find_spec('dask')`` is then None), so pint's dask
# support is off in this process; dask itself imports normally afterwards (``sweep --executor dask``).
_HIDE_DASK = "dask" not in sys.modules
if _HIDE_DASK:
    sys.modules["dask"] = None  # type: ignore[assignment]
try:
    import pint
finally:
    if _HIDE_DASK:
        del sys.modules["dask"]

#: The fundamental dimensions, in the order of :attr:`Dimension.exponents`.
BASE_DIMENSIONS: tuple[str, ...] = ("M", "L", "T", "A", "Theta")
_PINT_NAMES: dict[str, str] = {
    "[mass]": "M",
    "[length]": "L",
    "[time]": "T",
    "[current]": "A",
    "[temperature]": "Theta",
}


@cache
def unit_registry() -> pint.UnitRegistry:
    """The one pint registry of the package (pint quantities of two registries never mix).

    pint keeps its parsed unit definitions in the user's cache folder (``cache_folder=":auto:"``,
    e.g. ``~/.cache/pint``): building the registry from it takes about 0.05 s of CPU instead of
    0.2-0.3 s, the largest part of a short command such as ``pi-groups``. The cache is keyed by
    the definitions' content. A cache that cannot be used (a read-only home, a file being written
    by another process) is not an error: the registry is then built from the definitions.
    """
    try:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
    except Exception:  # OSError, a truncated pickle (EOFError, UnpicklingError), ...
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


@dataclass(frozen=True)
class Dimension:
    """Exact exponents ``(a, b, c, d, e)`` of ``M^a L^b T^c A^d Theta^e``."""

    exponents: tuple[Fraction, Fraction, Fraction, Fraction, Fraction] = (
        Fraction(0),
        Fraction(0),
        Fraction(0),
        Fraction(0),
        Fraction(0),
    )

    @classmethod
    def of(cls, M: float = 0, L: float = 0, T: float = 0, A: float = 0, Theta: float = 0) -> Dimension:
        """Build from exponents given as ints, Fractions or strings like ``"1/2"``."""
        return cls(tuple(Fraction(x) for x in (M, L, T, A, Theta)))  # type: ignore[arg-type]

    @classmethod
    def parse(cls, text: str) -> Dimension:
        """Parse ``"M L^2 T^-2"`` (the form :meth:`__str__` writes); ``"1"`` is dimensionless."""
        exps = dict.fromkeys(BASE_DIMENSIONS, Fraction(0))
        for token in text.split():
            if token == "1":
                continue
            name, _, power = token.partition("^")
            if name not in exps:
                raise ValueError(f"unknown dimension {name!r} in {text!r}; expected one of {BASE_DIMENSIONS}")
            exps[name] += Fraction(power) if power else Fraction(1)
        return cls(tuple(exps[n] for n in BASE_DIMENSIONS))  # type: ignore[arg-type]

    def __mul__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a + b for a, b in zip(self.exponents, other.exponents, strict=True)))  # type: ignore[arg-type]

    def __truediv__(self, other: Dimension) -> Dimension:
        return Dimension(tuple(a - b for a, b in zip(self.exponents, other.exponents, strict=True)))  # type: ignore[arg-type]

    def __pow__(self, power: int | Fraction) -> Dimension:
        p = Fraction(power)
        return Dimension(tuple(a * p for a in self.exponents))  # type: ignore[arg-type]

    @property
    def dimensionless(self) -> bool:
        return all(e == 0 for e in self.exponents)

    def __str__(self) -> str:
        parts = [name if e == 1 else f"{name}^{e}" for name, e in zip(BASE_DIMENSIONS, self.exponents, strict=True) if e != 0]
        return " ".join(parts) if parts else "1"

    def __repr__(self) -> str:
        return f"Dimension({str(self)!r})"


DIMENSIONLESS = Dimension()
MASS = Dimension.of(M=1)
LENGTH = Dimension.of(L=1)
TIME = Dimension.of(T=1)
FREQUENCY = Dimension.of(T=-1)
INERTIA = Dimension.of(M=1, L=2)
TORQUE = Dimension.of(M=1, L=2, T=-2)
FORCE = Dimension.of(M=1, L=1, T=-2)
ACCELERATION = Dimension.of(L=1, T=-2)


@dataclass(frozen=True)
class Quantity:
    """A parsed value: SI magnitude, its dimension, and the text it came from."""

    value: float
    dimension: Dimension
    text: str

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        si = format_si(self.value, self.dimension)
        return f"Quantity({self.text!r}, SI {si})" if si.replace(".0 ", " ") != self.text else f"Quantity({self.text!r})"


def _dimension_of(q: pint.Quantity, file: str | Path | None, key: str, text: object) -> Dimension:
    exps = dict.fromkeys(BASE_DIMENSIONS, Fraction(0))
    for pint_name, power in q.dimensionality.items():
        if pint_name not in _PINT_NAMES:
            raise InputError(file, key, text, f"a unit built from kg, m, s, A and K (got dimension {pint_name})")
        frac = Fraction(power).limit_denominator(1000)
        exps[_PINT_NAMES[pint_name]] = frac
    return Dimension(tuple(exps[n] for n in BASE_DIMENSIONS))  # type: ignore[arg-type]


_TOKEN = re.compile(r"\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|[A-Za-z_][A-Za-z_0-9]*|\*\*|\S")


#: Longest quantity text accepted (a value with a unit is short; longer text is a mistake).
MAX_TEXT = 200
#: Largest exponent written after ``^`` or ``**`` (``m^2``, ``s^-3``): pint would evaluate any power.
MAX_EXPONENT = 12
#: Magnitudes of a quantity in SI, outside which it is refused (beyond any physical arm, and
#: small enough that products of a few parameters stay finite in double precision).
MAX_MAGNITUDE, MIN_MAGNITUDE = 1e30, 1e-30


def _check_exponents(tokens: list[str], text: str, file: str | Path | None, key: str) -> None:
    """Each ``^`` or ``**`` is followed by one small number (``m^2``, ``s**-1``, ``m^(1/2)``), never by another power."""
    for i, t in enumerate(tokens):
        if t not in ("^", "**"):
            continue
        rest = tokens[i + 1 :]
        if rest[:1] in (["-"], ["+"]):
            rest = rest[1:]
        inner = rest[1:]
        if inner[:1] in (["-"], ["+"]):
            inner = inner[1:]
        if rest[:1] == ["("] and len(inner) >= 4 and inner[1] == "/" and inner[3] == ")":
            exponent, after = [inner[0], inner[2]], inner[4:]
        else:
            exponent, after = rest[:1], rest[1:]
        try:
            values = [float(e) for e in exponent]
        except ValueError:
            values = []
        if not values or any(abs(v) > MAX_EXPONENT for v in values) or after[:1] in (["^"], ["**"]):
            raise InputError(file, key, text, f"a unit whose powers are single numbers of at most {MAX_EXPONENT}, e.g. 'm/s^2' or 'kg*m^2'")


def _check_written_form(text: str, file: str | Path | None, key: str) -> None:
    """Reject what pint would silently multiply: ``'60 kg 3'`` (180 kg), ``'60 kg, 3'``, a bare ``'kg'``;
    and what it would take forever to evaluate (``'9**9**9 kg'``, a text of thousands of characters).

    A number may start the text or follow an operator or an opening parenthesis (or be the
    ``1`` of a reciprocal unit such as ``1/s``); a unit
    expression must come with a number (``pi`` counts as one).
    """
    if len(text) > MAX_TEXT:
        raise InputError(file, key, text, f"a number with a unit, at most {MAX_TEXT} characters")
    tokens = _TOKEN.findall(text)
    _check_exponents(tokens, text, file, key)
    if not any(t[0].isdigit() or t[0] == "." or t == "pi" for t in tokens):
        raise InputError(file, key, text, "a number with a unit, e.g. '60 kg' (no number was given)")
    previous = None
    for i, t in enumerate(tokens):
        if t in {",", ";"}:
            raise InputError(file, key, text, "one number with a unit (found a separator)")
        is_number = t[0].isdigit() or t[0] == "."
        reciprocal_unit = t == "1" and tokens[i + 1 : i + 2] == ["/"]  # '1 1/s'
        if is_number and not reciprocal_unit and previous is not None and previous not in {"*", "**", "/", "^", "(", "-", "+"}:
            raise InputError(file, key, text, "one number with a unit (a second number follows without an operator)")
        previous = t


def parse_quantity(text: object, *, file: str | Path | None = None, key: str = "value", bounded: bool = True) -> Quantity:
    """Parse ``"0.72 kg*cm^2"`` (or a bare number, which is dimensionless) into SI.

    Raises :class:`InputError` naming ``file`` and ``key`` when the text is not a quantity, or
    (``bounded``, the default for every input) when its SI magnitude is outside
    ``[MIN_MAGNITUDE, MAX_MAGNITUDE]`` (and not 0): no arm has such a value, and products of a few
    parameters would overflow.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise InputError(file, key, text, "a number with a unit, e.g. '60 kg' or '1.64 m/s^2'")
    if isinstance(text, str):
        _check_written_form(text, file, key)
    ureg = unit_registry()
    try:
        q = ureg.Quantity(text) if isinstance(text, str) else ureg.Quantity(float(text))
        q = q.to_base_units()
        magnitude = float(q.magnitude)
    except Exception as exc:  # pint's parser raises assorted errors on malformed text (TokenError, AssertionError, ...)
        raise InputError(file, key, text, f"a number with a unit pint understands ({str(exc) or type(exc).__name__})") from None
    if not math.isfinite(magnitude):
        raise InputError(file, key, text, "a finite number")
    if bounded and magnitude != 0 and not MIN_MAGNITUDE <= abs(magnitude) <= MAX_MAGNITUDE:
        raise InputError(file, key, text, f"a value between {MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g} in SI units (or 0), got {magnitude:.3g}")
    return Quantity(magnitude, _dimension_of(q, file, key, text), str(text))


def display_si(value: float, dimension: Dimension, digits: int = 6) -> str:
    """For tables: ``digits`` significant digits in SI base units (``format_si`` keeps all)."""
    full = format_si(value, dimension)
    unit = full.partition(" ")[2]
    return f"{value:.{digits}g}" + (f" {unit}" if unit else "")


#: Names people write for the compound SI units of a manipulator's parameters (for display).
NAMED_UNITS: dict[tuple[int, ...], str] = {
    (1, 1, -2, 0, 0): "N",
    (1, 2, -2, 0, 0): "N*m",  # a torque (and Coulomb friction torque)
    (1, 2, -1, 0, 0): "N*m*s",  # viscous friction, Eq. 18
    (1, -1, -2, 0, 0): "Pa",
}


def unit_name(dimension: Dimension) -> str:
    """The unit of ``dimension`` as people write it: ``N*m`` for a torque, ``N*m*s`` for viscous
    friction, else SI base units (``kg*m^2``); ``""`` when dimensionless."""
    key = tuple(int(e) if e.denominator == 1 else None for e in dimension.exponents)
    return NAMED_UNITS.get(key, format_si(1.0, dimension).partition(" ")[2])  # type: ignore[arg-type]


def format_si(value: float, dimension: Dimension) -> str:
    """Write an SI value with its base units, e.g. ``7.2e-05 kg m^2``."""
    units = {"M": "kg", "L": "m", "T": "s", "A": "A", "Theta": "K"}
    parts = []
    for name, e in zip(BASE_DIMENSIONS, dimension.exponents, strict=True):
        if e == 0:
            continue
        power = str(e) if e.denominator == 1 else f"({e})"
        parts.append(units[name] if e == 1 else f"{units[name]}^{power}")
    return repr(float(value)) + (" " + "*".join(parts) if parts else "")
