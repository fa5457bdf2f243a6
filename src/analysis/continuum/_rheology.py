"""Mixture rheology of Tripathi & Khakhar (2011b) as used in §3.3 of Tripathi & Khakhar (2013).

Dimensionless (table 1: mass m_L, length d, time (d/g)^1/2).  On an inclined plane at
inclination θ the ratio of shear stress to pressure is fixed by the momentum balance,

    μ = tanθ / (1 − a tanθ)                                   (3.40)

so the μ(I) law (3.38) inverted gives a *constant* inertial number

    I = I0 (μ − μs) / (μm − μ)                                (3.41)

and the linear dilatancy law gives a constant packing fraction

    φ = φmax − (φmax − φmin) I                                (3.34)

Parameters default to table 2: φmax 0.59, φmin 0.44, I0 0.434, μs tan 20.16°,
μm tan 37.65°, a 2/30.

The flowing range of θ is where μs < μ(θ) < μm and φ(I) > 0.  With table 2 this is
19.71° < θ < 34.89° (μ = μs at tanθ = μs/(1 + a μs), i.e. 19.71°, slightly below 20.16°
because of the normal-stress anisotropy a; φ reaches 0 at I = φmax/(φmax − φmin) = 3.93,
θ = 34.89°, before μ reaches μm at 36.27°).  For I ≥ 1 (θ ≥ 31.89° with table 2) the
linear law puts φ ≤ φmin, outside the dense range the law was fitted to; the solvers flag
that as a dilute regime but still compute it.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Mapping

from analysis.core.contact import PARTICLE_VOLUME  # the particles of table 1 (one definition)

__all__ = ["PARTICLE_VOLUME", "Rheology", "RheologyFileError", "TABLE2", "FlowConstants", "flowing_range",
           "flow_constants", "read_rheology_file", "resolve_rheology"]

#: the version of the rheology fit file that :func:`read_rheology_file` reads
FIT_FILE_VERSION = 1
#: the rheology parameters a fit file must give, in :class:`Rheology` order
FIT_FILE_PARAMETERS = ("mu_s", "mu_m", "I0", "phi_max", "phi_min", "a")


class RheologyFileError(ValueError):
    """A rheology fit file that cannot be used (missing, malformed, out of range)."""




@dataclass(frozen=True)
class Rheology:
    """Parameters of the mixture rheology (table 2 of the paper by default)."""

    phi_max: float = 0.59
    phi_min: float = 0.44
    I0: float = 0.434
    mu_s: float = math.tan(math.radians(20.16))
    mu_m: float = math.tan(math.radians(37.65))
    a: float = 2.0 / 30.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"rheology.{f.name} must be a finite number, got {v!r}")
        if self.phi_max <= 0:
            raise ValueError(f"rheology.phi_max must be > 0, got {self.phi_max}")
        if self.phi_min < 0 or self.phi_min > self.phi_max:
            raise ValueError(
                f"rheology.phi_min must satisfy 0 <= phi_min <= phi_max, got {self.phi_min}"
            )
        if self.I0 <= 0:
            raise ValueError(f"rheology.I0 must be > 0, got {self.I0}")
        if not 0 < self.mu_s < self.mu_m:
            raise ValueError(
                f"rheology.mu_s, mu_m must satisfy 0 < mu_s < mu_m, got {self.mu_s}, {self.mu_m}"
            )
        if self.a < 0:
            raise ValueError(f"rheology.a must be >= 0, got {self.a}")

    def as_attrs(self) -> dict[str, float]:
        return {f"rheology_{k}": float(v) for k, v in asdict(self).items()}


TABLE2 = Rheology()


def resolve_rheology(rheology: Rheology | Mapping[str, float] | None) -> Rheology:
    """``None`` -> table 2; a mapping overrides individual table-2 entries; a path (str or
    :class:`os.PathLike`) is a fit file (:func:`read_rheology_file`)."""
    if rheology is None:
        return TABLE2
    if isinstance(rheology, (str, os.PathLike)):
        return read_rheology_file(rheology)
    if isinstance(rheology, Rheology):
        return rheology
    if isinstance(rheology, Mapping):
        unknown = set(rheology) - {f.name for f in fields(Rheology)}
        if unknown:
            raise ValueError(
                f"rheology has unknown keys {sorted(unknown)}; allowed: "
                f"{[f.name for f in fields(Rheology)]}"
            )
        return replace(TABLE2, **{k: float(v) for k, v in rheology.items()})
    raise ValueError(f"rheology must be None, a Rheology, a mapping or a fit file path, got {type(rheology).__name__}")


def read_rheology_file(path) -> Rheology:
    """The :class:`Rheology` of a fit file (``rheology.json``, written by
    :mod:`analysis.fits.rheology`), refused with a clear error when the file is not one, a
    parameter is missing or not a finite number, or the law is out of range."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except FileNotFoundError:
        raise RheologyFileError(f"rheology fit file {path} does not exist") from None
    except json.JSONDecodeError as error:
        raise RheologyFileError(f"rheology fit file {path} is not JSON: {error}") from None
    if not isinstance(document, dict) or document.get("kind") != "rheology":
        raise RheologyFileError(f"{path} is not a rheology fit file (no \"kind\": \"rheology\")")
    if document.get("fit_file_version") != FIT_FILE_VERSION:
        raise RheologyFileError(f"{path}: fit_file_version {document.get('fit_file_version')!r}, "
                               f"this code reads {FIT_FILE_VERSION}")
    parameters = document.get("parameters")
    if not isinstance(parameters, dict):
        raise RheologyFileError(f"{path}: no \"parameters\" object")
    missing = [name for name in FIT_FILE_PARAMETERS if name not in parameters]
    if missing:
        raise RheologyFileError(f"{path}: missing parameter(s) {', '.join(missing)}; a rheology "
                               f"fit file needs {', '.join(FIT_FILE_PARAMETERS)}")
    values = {}
    for name in FIT_FILE_PARAMETERS:
        entry = parameters[name]
        value = entry.get("value") if isinstance(entry, dict) else entry
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise RheologyFileError(f"{path}: parameter {name} is {value!r}, not a finite number")
        values[name] = float(value)
    try:
        rheology = Rheology(**values)
    except ValueError as error:
        raise RheologyFileError(f"{path}: out of range: {error}") from None
    if rheology.phi_min <= 0 or rheology.phi_max >= 0.7405:
        raise RheologyFileError(f"{path}: out of range: packing fractions must lie in (0, 0.7405) "
                               f"(the densest sphere packing), got phi_min {rheology.phi_min}, "
                               f"phi_max {rheology.phi_max}")
    if rheology.a * math.tan(math.radians(45.0)) >= 1.0:
        raise RheologyFileError(f"{path}: out of range: a = {rheology.a} makes the pressure of "
                               "eq. 3.33 negative below 45°")
    return rheology


def _mu_of_I(rh: Rheology, inertial: float) -> float:
    """μ(I) of (3.38)."""
    if math.isinf(inertial):
        return rh.mu_m
    x = inertial / rh.I0
    return (rh.mu_s + x * rh.mu_m) / (1.0 + x)


def _theta_of_mu(rh: Rheology, mu: float) -> float:
    """Inverse of (3.40): tanθ = μ / (1 + a μ), in degrees."""
    return math.degrees(math.atan(mu / (1.0 + rh.a * mu)))


def flowing_range(rheology: Rheology | Mapping[str, float] | None = None) -> dict[str, float]:
    """Inclinations (degrees) bounding steady flow in the model.

    Returns ``theta_min`` (μ = μs, I = 0), ``theta_max`` (the smaller of the angle at which
    μ reaches μm and the angle at which φ(I) of (3.34) reaches 0) and ``theta_dilute``
    (I = 1, φ = φmin; ``inf`` if not reached inside the range).
    """
    rh = resolve_rheology(rheology)
    theta_min = _theta_of_mu(rh, rh.mu_s)
    if rh.phi_max > rh.phi_min:
        i_zero = rh.phi_max / (rh.phi_max - rh.phi_min)
        theta_max = _theta_of_mu(rh, _mu_of_I(rh, i_zero))
    else:
        theta_max = _theta_of_mu(rh, rh.mu_m)
    theta_dilute = _theta_of_mu(rh, _mu_of_I(rh, 1.0))
    if theta_dilute >= theta_max:
        theta_dilute = math.inf
    return {"theta_min": theta_min, "theta_max": theta_max, "theta_dilute": theta_dilute}


@dataclass(frozen=True)
class FlowConstants:
    """Quantities that are uniform through the layer at a given inclination."""

    theta_deg: float
    sin: float
    cos: float
    tan: float
    mu: float  # (3.40)
    inertial_number: float  # (3.41)
    packing_fraction: float  # (3.34)
    pressure_factor: float  # cosθ (1 − a tanθ), P = pressure_factor * M   (3.33)
    dilute: bool  # I >= 1  (φ <= φmin)


def flow_constants(theta_deg: float, rh: Rheology) -> FlowConstants:
    """Evaluate (3.40), (3.41), (3.34); raise ``ValueError`` outside the flowing range."""
    try:
        theta = float(theta_deg)
    except (TypeError, ValueError):
        raise ValueError(f"theta_deg must be a number, got {theta_deg!r}") from None
    rng = flowing_range(rh)
    msg = (
        f"theta_deg={theta!r} is outside the flowing range of the rheology: need "
        f"{rng['theta_min']:.4f} < theta_deg < {rng['theta_max']:.4f} degrees "
        f"(mu_s < mu(theta) = tan(theta)/(1 - a tan(theta)) < mu_m and "
        f"phi = phi_max - (phi_max - phi_min) I > 0)"
    )
    if not math.isfinite(theta) or not 0.0 < theta < 90.0:
        raise ValueError(msg)
    t = math.tan(math.radians(theta))
    denom = 1.0 - rh.a * t
    if denom <= 0:
        raise ValueError(msg)
    mu = t / denom
    if not rh.mu_s < mu < rh.mu_m:
        raise ValueError(msg)
    inertial = rh.I0 * (mu - rh.mu_s) / (rh.mu_m - mu)
    phi = rh.phi_max - (rh.phi_max - rh.phi_min) * inertial
    if not phi > 0 or not inertial > 0:
        raise ValueError(msg)
    return FlowConstants(
        theta_deg=theta,
        sin=math.sin(math.radians(theta)),
        cos=math.cos(math.radians(theta)),
        tan=t,
        mu=mu,
        inertial_number=inertial,
        packing_fraction=phi,
        pressure_factor=math.cos(math.radians(theta)) * denom,
        dilute=inertial >= 1.0,
    )
