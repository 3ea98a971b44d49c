"""How every number of the report, the analyses' sections and the commands' summaries is
printed.

One module decides, so a number reads the same wherever it appears and a missing one is
always spelt the same way: NaN is ``nan``, an infinity ``inf`` (``-inf``, and ``+inf``
where the format shows the sign), with the unit after it as for any number
(``nan %``). A table cell of a value that does not exist (a claim not evaluated has no
effect; a claim without a t statistic) is left empty by the table, not spelt.

- ``number``: the prose and tables' number, ``digits`` significant digits, an exponent
  outside [1e-3, 1e5), zero as ``0``;
- ``percent``: a fraction as a signed percentage with fixed decimals (a value too small
  for them in one-digit exponent form, so it does not read as zero);
- ``general``, ``scientific``, ``fixed``: Python's ``g``, ``e`` and ``f`` formats (with
  ``signed`` the ``+``), for the numbers whose format is part of what they say (a
  tolerance ``1e-10``, a determinant to seven digits, a wall time in tenths of a second);
- ``measured``, ``measured_relative``: a number a simulation computed, as ``number`` prints
  it, except that a magnitude below a floor prints as ``< floor`` (``< 1e-10``): the
  floors are the levels below which two CPU kinds (vector widths, FMA) give different
  digits, so the report's text is the same on every machine.
"""

from __future__ import annotations

import math

__all__ = ["ABSOLUTE_FLOOR", "EXPONENT_RANGE", "NAN", "RELATIVE_FLOOR", "below_floor", "fixed",
           "general", "measured", "measured_difference", "measured_percent",
           "measured_relative", "number", "percent", "scientific"]

#: how NaN is printed, everywhere
NAN = "nan"
#: ``number`` prints magnitudes in [low, high) without an exponent
EXPONENT_RANGE = (1e-3, 1e5)
#: a computed value of magnitude below this (in its own unit) is at rounding level: its
#: digits depend on the CPU kind that computed it (one sum of ~1e4 steps of order-one
#: terms rounds at ~1e-12; the claims' absolute equivalence tolerance is 1e-10)
ABSOLUTE_FLOOR = 1e-10
#: a relative difference of two computed values below this is rounding: two CPU kinds
#: differ at about 1e-11 relative (the claims' relative equivalence tolerance is 1e-9)
RELATIVE_FLOOR = 1e-9


def _special(x: float, signed: bool = False) -> str | None:
    """``nan``, ``inf`` / ``-inf`` (``+inf`` when ``signed``), or None for a finite ``x``."""
    if math.isnan(x):
        return NAN
    if math.isinf(x):
        return "-inf" if x < 0 else ("+inf" if signed else "inf")
    return None


def number(x, digits: int = 4, *,
           exponent_range: tuple[float, float] | None = EXPONENT_RANGE) -> str:
    """A number as the report prints it: ``digits`` significant digits, zero as ``0``.

    Magnitudes inside ``exponent_range`` have no exponent, others ``digits - 1``
    decimals and an exponent; with ``exponent_range=None`` Python's ``g`` decides. A
    value that is not a number (text, a count's label) is printed as ``str`` does.
    """
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return str(x)
    special = _special(x)
    if special is not None:
        return special
    if x == 0:
        return "0"
    if exponent_range is None:
        return f"{x:.{digits}g}"
    low, high = exponent_range
    return f"{x:.{digits}g}" if low <= abs(x) < high else f"{x:.{digits - 1}e}"


def percent(fraction: float, decimals: int = 2, *, signed: bool = True, tiny: bool = True,
            unit: str = " %") -> str:
    """``fraction`` as a percentage with ``decimals`` decimals and ``unit`` after it.

    With ``tiny`` a non-zero percentage smaller than the last decimal shows in exponent
    form with one decimal (``+3.2e-05 %``), so it does not print as zero.
    """
    x = 100 * fraction
    special = _special(x, signed)
    if special is not None:
        return special + unit
    sign = "+" if signed else ""
    if tiny and x != 0 and abs(x) < 10.0 ** -decimals:
        return f"{x:{sign}.1e}{unit}"
    return f"{x:{sign}.{decimals}f}{unit}"


def general(x: float, digits: int | None = None, *, signed: bool = False) -> str:
    """Python's ``g`` format (``digits`` significant digits, default 6)."""
    special = _special(x, signed)
    if special is not None:
        return special
    sign = "+" if signed else ""
    return f"{x:{sign}g}" if digits is None else f"{x:{sign}.{digits}g}"


def scientific(x: float, digits: int, *, signed: bool = False) -> str:
    """Python's ``e`` format with ``digits`` decimals (``1.235e-14``)."""
    special = _special(x, signed)
    if special is not None:
        return special
    return f"{x:{'+' if signed else ''}.{digits}e}"


def fixed(x: float, decimals: int, *, signed: bool = False) -> str:
    """Python's ``f`` format with ``decimals`` decimals (``0.25``, ``+1.20``)."""
    special = _special(x, signed)
    if special is not None:
        return special
    return f"{x:{'+' if signed else ''}.{decimals}f}"


def below_floor(floor: float) -> str:
    """How a value below ``floor`` is printed: ``< 1e-10`` (``scientific`` with no decimals)."""
    return f"< {scientific(floor, 0)}"


def measured(x, digits: int = 4, *, floor: float = ABSOLUTE_FLOOR, signed: bool = False,
             exact_zero: bool = True) -> str:
    """A computed number as ``number`` prints it (``signed``: with its sign, exponent form
    with ``digits - 1`` decimals), but a non-zero magnitude below ``floor`` as
    ``below_floor(floor)``, so digits at rounding level are never printed. With
    ``exact_zero`` a zero stays ``0`` (a standard deviation of one realisation), else it
    is below the floor too (a difference of two equal computations, zero on one CPU kind
    and rounding on another)."""
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return str(x)
    if math.isfinite(x) and (x != 0 or not exact_zero) and abs(x) < floor:
        return below_floor(floor)
    if signed:
        return scientific(x, digits - 1, signed=True)
    return number(x, digits)


def measured_difference(diff: float, scale: float, digits: int = 4, *,
                        floor: float = RELATIVE_FLOOR) -> str:
    """A signed difference of two computed values of magnitude about ``scale``, in exponent
    form with at most ``digits`` significant digits and no more than are above the
    rounding of the values (a relative ``floor`` of ``scale``): a difference of two
    nearly equal values keeps only its leading digits (``-2.6e-08``, not ``-2.630e-08``)."""
    if not math.isfinite(diff) or diff == 0 or not math.isfinite(scale) or scale == 0:
        return measured(diff, digits, signed=True)
    meaningful = math.floor(math.log10(abs(diff) / (floor * abs(scale))))
    return measured(diff, max(1, min(digits, meaningful)), signed=True)


def measured_percent(fraction: float, decimals: int = 2, *,
                     floor: float = RELATIVE_FLOOR) -> str:
    """A computed relative effect as ``percent`` prints it, or ``< 1e-07 %`` (the floor
    as a percentage) when its magnitude is below ``floor`` (zero included)."""
    if math.isfinite(fraction) and abs(fraction) < floor:
        return f"< {scientific(100 * floor, 0)} %"
    return percent(fraction, decimals)


def measured_relative(x: float, digits: int = 2, *, floor: float = RELATIVE_FLOOR) -> str:
    """A computed relative difference in exponent form (``digits - 1`` decimals), or
    ``below_floor(floor)`` when its magnitude is below ``floor`` (zero included: an exact
    zero on one CPU kind is rounding on another)."""
    if math.isfinite(x) and abs(x) < floor:
        return below_floor(floor)
    return scientific(x, digits - 1)
