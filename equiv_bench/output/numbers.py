"""Numbers as engineers write them on the pages: one format per kind of figure.

* :func:`sig` - a value to ``digits`` significant digits (4 by default, 6 at most), plain
  notation between 1e-3 and 1e6, otherwise ``1.234e-07``.
* :func:`si` - a value in a named SI unit with a prefix, ``69 GPa``, ``139.7 g``, ``2.5 mN*m``:
  the mantissa between 1 and 1000 (a unit containing ``kg`` is prefixed on ``g``).
* :func:`percent` - a relative difference, ``+10.00%``, or ``3.1e-15`` when below 1e-4 (the
  same rule as :func:`equiv_bench.experiment.verdict.percent_or_e`, signed).
* :func:`margin` - how many times a figure is its limit: ``x1.50`` over, ``x0.42`` under.
* :func:`with_interval` - an identified value to the precision of its interval: the interval to
  2 significant digits and the value to the same decimal place, ``1.27020 ± 0.00024``.
"""

from __future__ import annotations

import math
import re

#: SI prefixes by power of a thousand.
PREFIXES = {-5: "f", -4: "p", -3: "n", -2: "µ", -1: "m", 0: "", 1: "k", 2: "M", 3: "G", 4: "T"}


def sig(x: float | int | None, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits: plain notation for 1e-3 <= |x| < 1e6, else scientific."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    x = float(x)
    if not math.isfinite(x):
        return "inf" if x > 0 else "-inf" if x < 0 else "nan"
    if x == 0:
        return "0"
    digits = max(1, min(int(digits), 17))
    if 1e-3 <= abs(x) < 1e6:
        decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
        text = f"{x:.{decimals}f}"
        return text
    return f"{x:.{digits - 1}e}"


def si(value: float, unit: str, digits: int = 4) -> str:
    """``value`` in ``unit`` with an SI prefix so the mantissa lies in [1, 1000), ``digits`` significant digits.

    A unit starting with ``kg`` is prefixed on grams (``0.1397 kg`` -> ``139.7 g``); a unit
    ``rad`` or an empty one is left without a prefix."""
    if not math.isfinite(value) or value == 0 or not unit or unit.startswith(("rad", "1", "%", "°")):
        return f"{sig(value, digits)} {unit}".strip()
    base, scale = unit, 1.0
    if unit.startswith("kg"):
        if abs(value) >= 1:
            return f"{sig(value, digits)} {unit}"
        base, scale = unit[1:], 1e3  # grams
    power = math.floor(math.log10(abs(value * scale)) / 3)
    power = max(min(PREFIXES), min(max(PREFIXES), power))
    mantissa = value * scale / 1000.0**power
    if round(abs(mantissa), max(0, digits - 3)) >= 1000 and power + 1 in PREFIXES:
        power, mantissa = power + 1, mantissa / 1000
    prefix = PREFIXES[power]
    return f"{sig(mantissa, digits)} {prefix}{base}"


def percent(x: float | None, digits: int = 3) -> str:
    """A relative difference, signed: ``+10.00%`` (``digits`` significant digits), or ``3.1e-15`` when below 1e-4."""
    if x is None:
        return "-"
    if not math.isfinite(x):
        return "inf"
    if x == 0:
        return "0"
    if abs(x) < 1e-4:
        return f"{x:+.1e}"
    return ("+" if x > 0 else "") + sig(100 * x, digits) + "%"


def margin(value: float, limit: float) -> str:
    """``value / limit`` as a factor: ``x1.50`` (over the limit) or ``x0.42`` (within)."""
    if limit == 0 or not math.isfinite(value):
        return "-"
    ratio = value / limit
    return f"×{sig(ratio, 3)}" if ratio >= 1e-3 else f"×{ratio:.1e}"


def with_interval(value: float | None, interval: float | None) -> str:
    """``value ± interval``: the interval to 2 significant digits, the value to the same decimal place."""
    if value is None:
        return "-"
    if interval is None or not math.isfinite(interval) or interval <= 0:
        return sig(value, 6)
    place = math.floor(math.log10(interval)) - 1  # 2 significant digits of the interval
    decimals = max(0, -place)
    if abs(value) >= 1e6 or (abs(value) < 1e-3 and value != 0 and decimals > 8):
        return f"{value:.{max(1, math.floor(math.log10(abs(value))) - place)}e} ± {interval:.1e}"
    return f"{round(value, -place):.{decimals}f} ± {round(interval, -place):.{decimals}f}"


_NUMBER_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
#: Base-unit soup (as :func:`equiv_bench.similitude.units.format_si` writes it) -> the unit people write.
NAMED = {
    "kg*m^-1*s^-2": "Pa",
    "kg*m^2*s^-2": "N*m",
    "kg*m*s^-2": "N",
    "kg*m^2*s^-1": "N*m*s",
    "kg*s^-2": "N/m",
    "m*s^-2": "m/s^2",
    "s^-1": "1/s",
    "s^-2": "1/s^2",
}


def readable_quantity(text: str, digits: int = 4, *, always: bool = False) -> str:
    """A value as written or computed (``12100000000.0 kg*m^-1*s^-2``) as people write it (``12.10 GPa``).

    Text that is not a number with a unit is returned unchanged, and so is a short number in a
    named unit as a file writes it (``69 GPa``), unless ``always``."""
    m = _NUMBER_UNIT.match(str(text))
    if m is None:
        return str(text)
    value, unit = float(m.group(1)), m.group(2)
    if not always and unit not in NAMED and len(m.group(1).lstrip("+-").replace(".", "").strip("0")) <= 7:
        return str(text)  # as the file writes it
    unit = NAMED.get(unit, unit)
    if unit in ("1/s", "1/s^2", "N*m*s", "N/m") or "^" in unit:
        return f"{sig(value, digits)} {unit}".strip()
    return si(value, unit, digits)
