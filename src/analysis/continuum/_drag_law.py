"""The Stokes drag coefficient as a law of the packing fraction, c(φ) (§4.1, eq. 3.28).

The tracer study fits c at several inclinations and a line c(φ) = c₀ + c₁ φ through them
(:mod:`analysis.fits.drag`); downstream, the predictor evaluates it at its own φ, clipped to
the fitted range (no extrapolation).  The law lives here, below the DEM, so that a DEM warm
start can evaluate it from plain numbers (:mod:`analysis.dem.targeted`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ClippedLinearDrag:
    """c(φ) = intercept + slope · clip(φ, phi_min, phi_max)."""

    intercept: float
    slope: float
    phi_min: float
    phi_max: float

    def __call__(self, phi):
        value = self.intercept + self.slope * np.clip(phi, self.phi_min, self.phi_max)
        return value if np.ndim(value) else float(value)

    def as_dict(self) -> dict:
        return {"intercept": self.intercept, "slope": self.slope, "phi_min": self.phi_min,
                "phi_max": self.phi_max}
