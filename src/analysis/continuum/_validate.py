"""Input checking shared by :func:`predict` and :func:`evolve`."""

from __future__ import annotations

import math
from numbers import Real
from typing import Callable

import numpy as np

__all__ = ["check_number", "check_inputs", "resolve_c"]


def check_number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        try:

            if isinstance(value, np.ndarray) and value.ndim == 0:
                value = value.item()
            elif isinstance(value, np.generic):
                value = value.item()
        except ImportError:  # pragma: no cover
            pass
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    return v


def check_inputs(mass_ratio, heavy_fraction, height, b) -> tuple[float, float, float, float]:
    m = check_number("mass_ratio", mass_ratio)
    if m <= 0:
        raise ValueError(f"mass_ratio must be > 0 (m_H/m_L), got {m!r}")
    f = check_number("heavy_fraction", heavy_fraction)
    if not 0.0 <= f <= 1.0:
        raise ValueError(f"heavy_fraction must lie in [0, 1] (total number fraction f_T), got {f!r}")
    h = check_number("height", height)
    if h <= 0:
        raise ValueError(f"height must be > 0 (layer thickness H in d), got {h!r}")
    bb = check_number("b", b)
    if bb <= 0:
        raise ValueError(f"b must be > 0 (diffusivity coefficient of D = b*shear_rate), got {bb!r}")
    return m, f, h, bb


def resolve_c(c: float | Callable[[float], float], phi: float) -> tuple[float, str]:
    """Stokes-law coefficient: a number, or a callable c(φ) evaluated at the (uniform) φ."""
    if callable(c):
        try:
            value = c(phi)
        except Exception as exc:
            raise ValueError(f"c(phi) failed at phi={phi!r}: {exc}") from exc
        v = check_number("c", value)
        name = getattr(c, "__name__", type(c).__name__)
        desc = f"callable {name}(phi) evaluated at phi={phi:.10g}"
    else:
        v = check_number("c", c)
        desc = "constant"
    if v <= 0:
        raise ValueError(f"c must be > 0 (Stokes-law drag coefficient), got {v!r}")
    return v, desc
