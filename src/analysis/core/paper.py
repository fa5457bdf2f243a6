"""Every number of Tripathi & Khakhar (2013, J. Fluid Mech. 717, 643–669) that the campaign
compares against or builds on, with the ± the paper prints and where it is stated.

A plain data module (standard library only): the fits, the campaign set-up, the headline
table and the figures all read the paper's numbers from here, so each exists once and can be
checked against the paper in one place.  Units are those of table 1 (mass m_L, length d,
time (d/g)^½, force m_L g).

Each entry is a :class:`PaperValue`: ``value`` (a number, or a (low, high) pair for a
stated range), ``error`` (the printed ±, ``None`` where the paper prints none, 0 for an
exact theoretical value), ``source`` (section, figure, table or equation) and ``note`` (the
paper's words, or how the number is read).  Where the paper prints no ±, the comparison
uses half a unit of the last printed digit (:func:`digit_uncertainty` of ``printed``).

Not here, because another module is their one home: the rheology of table 2
(``analysis.continuum.TABLE2``) and the simulation protocol of §2 as run
(``config.yaml``: box, H, e_n, k_n, lattice, spin-up).
"""

from __future__ import annotations

from dataclasses import dataclass


def digit_uncertainty(printed: str) -> float:
    """Half a unit of the last printed digit: '0.041' -> 0.0005, '3' -> 0.5."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


@dataclass(frozen=True)
class PaperValue:
    """One number of the paper (see the module docstring)."""

    value: float | tuple[float, float]
    error: float | None
    source: str
    note: str = ""
    #: the value as printed, where the paper gives no ±: its last digit sets the uncertainty
    printed: str | None = None

    @property
    def uncertainty(self) -> float:
        """The printed ±, else half a unit of the last printed digit."""
        if self.error is not None:
            return float(self.error)
        return digit_uncertainty(self.printed if self.printed is not None else f"{self.value:g}")


# ----------------------------------------------------------------------------- §2, §4.1: tracers
#: interparticle friction of every case of the paper but table 4's
FRICTION = PaperValue(0.5, None, "§2", "'the friction coefficient between the particles is μp = 0.5'")
#: tracer density of the tracer study: 16 tracers in a slab of thickness d of the 20 d × 20 d box
TRACERS_PER_AREA = PaperValue(16.0 / 400.0, None, "§2",
                              "16 tracers, well separated, in a slab of thickness d; box 20 d × 20 d")
#: time for a heavy-on-top mixture of H = 25 d to reach its segregated steady state
SEGREGATION_TIME = PaperValue(3000.0, None, "§2",
                              "approximate: 'the time to reach steady state ... with the heavy "
                              "particles on top is ~3000 (d/g)^½, due to the slow diffusion'")
#: tracer masses of fig 4 (m_H, in m_L)
TRACER_MASS_RATIOS = PaperValue((2.0, 20.0), None, "§4.1, fig 4", "'m_H = 2-20'")
#: inclinations of the tracer study (degrees)
TRACER_INCLINATIONS = PaperValue((22.0, 29.0), None, "§4.1, fig 4", "'θ = 22°-29°'")


# ----------------------------------------------------------------------------- tables 3-4: buoyancy
def _buoyancy_row(table: str, key: str, total, normal, tangential):
    """(F_b, F_n, F_t)/cosθ of one row of table 3 or 4, in the order of ``analysis.fits.buoyancy.PARTS``."""
    return tuple(PaperValue(v, e, f"{table}, {key}", f"{name}/cosθ")
                 for name, (v, e) in zip(("F_b", "F_n", "F_t"), (total, normal, tangential)))


#: inclination of table 4 (degrees)
TABLE4_INCLINATION = PaperValue(25.0, None, "table 4 caption", "'at an inclination of θ = 25°'")
#: table 3 (μp = 0.5, light particles only): θ (deg) -> (F_b, F_n, F_t)/cosθ
BUOYANCY_TABLE3 = {
    23.0: _buoyancy_row("table 3", "θ = 23°", (0.99, 0.01), (0.97, 0.05), (0.02, 0.04)),
    25.0: _buoyancy_row("table 3", "θ = 25°", (1.04, 0.05), (1.02, 0.07), (0.02, 0.04)),
    27.0: _buoyancy_row("table 3", "θ = 27°", (1.04, 0.06), (0.99, 0.06), (0.05, 0.04)),
    29.0: _buoyancy_row("table 3", "θ = 29°", (1.01, 0.03), (0.98, 0.05), (0.03, 0.02)),
}
#: table 4 (θ = 25°): μp -> (F_b, F_n, F_t)/cosθ; its μp = 0.5 row is table 3's θ = 25° row
BUOYANCY_TABLE4 = {
    0.5: _buoyancy_row("table 4", "μp = 0.5", (1.04, 0.05), (1.02, 0.07), (0.02, 0.04)),
    1.0: _buoyancy_row("table 4", "μp = 1.0", (1.01, 0.01), (1.00, 0.01), (0.02, 0.01)),
    2.0: _buoyancy_row("table 4", "μp = 2.0", (1.02, 0.02), (1.00, 0.02), (0.02, 0.01)),
}
#: granular Archimedes law in table-1 units: F_b = cosθ
BUOYANCY_THEORY = PaperValue(1.0, 0.0, "eq. 3.25 (§3.3)", "F_b/cosθ = 1 at every inclination")


# ----------------------------------------------------------------------------- §4.1: drag
#: Stokes-law coefficient of F_d = cπηvd
DRAG_COEFFICIENT = PaperValue(3.0, None, "§4.1, fig 5",
                              "'the value of c is close to the value observed for a Newtonian "
                              "fluid, i.e. c = 3'", printed="3")
#: sign of dc/dφ
DRAG_COEFFICIENT_TREND = PaperValue(-1.0, None, "§4.1, fig 5; abstract",
                                    "'c decreases with the solids fraction'")
#: largest Reynolds number Re = ρ_m v/η of the tracer cases (fig 4's m_H and θ)
MAX_REYNOLDS_NUMBER = PaperValue(0.185, None, "§4.1",
                                 "'the maximum value of the Reynolds number obtained is Re = 0.185'",
                                 printed="0.185")


# ----------------------------------------------------------------------------- §4.2: mixtures
#: b of D = b γ̇ (3.24, 3.31), fitted on the bulk bins of fig 12
DIFFUSIVITY_SLOPE = PaperValue(0.041, None, "§4.2, fig 12", "'gives b = 0.041 from the slope'",
                               printed="0.041")
#: the cases of fig 12 that give b = 0.041: θ = 25°, 50:50 mixtures of m_H = 1.5, 2 and 3
DIFFUSIVITY_SLOPE_INCLINATION = PaperValue(25.0, None, "§4.2, fig 12 caption",
                                           "'for a 50 : 50 mixture (by volume) at inclination "
                                           "angle θ = 25°'")
#: mass ratios of fig 12 (m_H, in m_L): 1.5 (triangles), 2 (squares), 3 (circles)
DIFFUSIVITY_SLOPE_MASS_RATIOS = PaperValue((1.5, 3.0), None, "§4.2, fig 12 caption",
                                           "'Circles denote to mass ratio m_H = 3, squares a mass "
                                           "ratio m_H = 2, and triangles a mass ratio m_H = 1.5'")
#: composition of fig 12: 50:50 by volume, i.e. f_T = 0.5 for particles of equal size
DIFFUSIVITY_SLOPE_HEAVY_FRACTION = PaperValue(0.5, None, "§4.2, fig 12 caption",
                                              "'a 50 : 50 mixture (by volume)'; equal diameters, "
                                              "so the number fraction f_T = 0.5")
#: D_H / D_L
DIFFUSIVITY_SPECIES_RATIO = PaperValue(1.0, 0.0, "§4.2, fig 8",
                                       "'the diffusivity of the heavy particles (D_H) is equal to "
                                       "that of the light particles (D_L), except at higher "
                                       "inclination angles'")
#: T_E / T_K, read from "one to two orders of magnitude"
TEMPERATURE_RATIO_RANGE = PaperValue((10.0, 100.0), None, "§4.2, figs 9, 11 (insets)",
                                     "'T_E is larger than the granular temperature T_K by one to "
                                     "two orders of magnitude'")
#: slope of [f(1−f)]⁻¹ df/dy against 1/T_E over its theoretical value −(m_H − 1) cosθ
SEGREGATION_SLOPE_RATIO = PaperValue(1.0, 0.0, "eq. 3.29 (dimensionless 3.23), §4.2, figs 13-14",
                                     "the slope is −(m_H − 1) cosθ, with no fitted parameter")
#: bulk φ of the mixtures at the ends of the inclination range: θ (deg) -> φ
PACKING_FRACTION_RANGE = {
    22.0: PaperValue(0.58, None, "§5", "'the packing fraction reduced from φ = 0.58 to φ = 0.5' "
                     "with increasing θ; the ends read as the 22°-29° of §4.1", printed="0.58"),
    29.0: PaperValue(0.50, None, "§5", "printed 'φ = 0.5'; read with two decimals like 0.58",
                     printed="0.50"),
}


def all_values() -> dict[str, PaperValue]:
    """Every entry of this module by name (table rows as ``NAME[key][part]``)."""
    out = {}
    for name, entry in globals().items():
        if isinstance(entry, PaperValue):
            out[name] = entry
        elif isinstance(entry, dict) and entry and all(
                isinstance(v, (PaperValue, tuple)) for v in entry.values()):
            for key, row in entry.items():
                if isinstance(row, PaperValue):
                    out[f"{name}[{key:g}]"] = row
                else:
                    for part, value in enumerate(row):
                        out[f"{name}[{key:g}][{part}]"] = value
    return out
