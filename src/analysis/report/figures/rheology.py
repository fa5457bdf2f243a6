"""The rheology figure: μ and φ against I in the bulk of the base flows (§3.3, eqs 3.34, 3.38).

One point per flow (bulk mean, block-average standard errors in both directions), the law
fitted to them (:mod:`analysis.fits.rheology`) with its 1σ band (jackknife covariance), the
paper's table-2 law as a dashed line, and the check points that were not fitted (other
heights, mixtures) as open symbols.
"""

from __future__ import annotations

import numpy as np

from analysis.continuum import TABLE2
from analysis.fits.rheology import friction_law, law_band, packing_law
from analysis.report.figures.common import LABEL, panels, save_figure


def _law_band(document: dict, law: str, inertial):
    """The fitted law and its 1σ band at ``inertial`` (the fit file's covariance)."""
    order = document["parameter_order"]
    values = [document["parameters"][k]["value"] for k in order]
    return law_band(values, document["covariance"], law, inertial)


def _checks_label(checks) -> str:
    heights = ", ".join(f"{h:g}" for h in sorted({c["height"] for c in checks}))
    mixtures = sum(c["mass_ratio"] != 1.0 for c in checks)
    kind = "mixtures" if mixtures == len(checks) else "flows"
    return f"not fitted: {len(checks)} {kind}, H = {heights} d"


def plot_rheology(document: dict, path) -> str:
    """μ(I) and φ(I): this DEM's flows, the fitted law and table 2."""
    fig, axes = panels(2, cols=2, width=3.8, height=3.4, sharey=False, ylabel=None)
    flows, checks = document["flows"], document.get("checks", [])
    inertial = np.array([f["inertial_number"] for f in flows])
    reach = max([inertial.max()] + [c["inertial_number"] for c in checks])
    span = np.linspace(0.5 * inertial.min(), 1.1 * reach, 200)
    for ax, law, name, paper in (
            (axes[0], "friction", "friction_coefficient",
             friction_law(span, TABLE2.mu_s, TABLE2.mu_m, TABLE2.I0)),
            (axes[1], "packing", "packing_fraction",
             packing_law(span, TABLE2.phi_max, TABLE2.phi_min))):
        centre, band = _law_band(document, law, span)
        test = document["one_law_tests"][law]
        ax.fill_between(span, centre - band, centre + band, color="C0", alpha=0.25, lw=0)
        ax.plot(span, centre, color="C0",
                label=f"fit (χ² {test['chi2']:.1f}, ν {test['dof']}, p {test['p_value']:.2f})")
        ax.plot(span, paper, color="k", ls="--", label="table 2 (paper)")
        ax.errorbar(inertial, [f[name] for f in flows], yerr=[f[f"{name}_stderr"] for f in flows],
                    xerr=[f["inertial_number_stderr"] for f in flows], fmt="o", color="C0",
                    ms=4, capsize=2, label=f"base flows, H = {flows[0]['height']:g} d")
        for f in flows:
            ax.annotate(f"{f['theta_deg']:g}°", (f["inertial_number"], f[name]), fontsize=6,
                        xytext=(3, -8 if law == "friction" else 3), textcoords="offset points")
        if checks:
            ax.errorbar([c["inertial_number"] for c in checks], [c[name] for c in checks],
                        yerr=[c[f"{name}_stderr"] for c in checks],
                        xerr=[c["inertial_number_stderr"] for c in checks], fmt="s",
                        mfc="none", color="C3", ms=4, capsize=2,
                        label=_checks_label(checks))
            for c in checks:
                if c["mass_ratio"] == 1.0:  # a base flow that was not fitted: its θ
                    ax.annotate(f"{c['theta_deg']:g}°", (c["inertial_number"], c[name]),
                                fontsize=6, xytext=(3, -8 if law == "friction" else 3),
                                textcoords="offset points")
        ax.set_xlabel(LABEL["inertial_number"])
        ax.set_ylabel(r"$\mu = |\tau_{xy}|/P$" if law == "friction" else LABEL["packing_fraction"])
        ax.legend(loc="upper left" if law == "friction" else "lower left", fontsize=6)
    fig.suptitle("Rheology of this DEM's bulk against table 2 (eqs 3.34, 3.38)")
    return save_figure(fig, path)
