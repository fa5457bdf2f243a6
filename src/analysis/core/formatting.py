"""The one formatter of a value and its standard error, used by the headline rows, the HTML
tables and the figure legends alike."""

from __future__ import annotations

import math
import numbers

#: what :func:`plus_minus` prints after a value whose error is missing
NO_ERROR_ESTIMATE = "(no error estimate)"


def is_finite_number(x) -> bool:
    """True for a finite real number (Python or NumPy scalar, or a 0-d array)."""
    if getattr(x, "ndim", None) == 0:
        x = x.item()
    return isinstance(x, numbers.Real) and math.isfinite(float(x))


def plus_minus(value, error, digits: int = 3) -> str:
    """``value ± error`` with ``digits`` decimals: "n/a" for a missing or non-finite value,
    "value (no error estimate)" for a missing or non-finite error."""
    if not is_finite_number(value):
        return "n/a"
    if not is_finite_number(error):
        return f"{value:.{digits}f} {NO_ERROR_ESTIMATE}"
    return f"{value:.{digits}f} ± {error:.{digits}f}"
