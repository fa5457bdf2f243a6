"""The mixture cases grouped into the scene's sweeps, for the figures of one sweep each.

The mixture cases are grouped into the scene's sweeps as configured
(``studies.mixture.sweeps``; the paper's are three one-parameter sweeps through θ = 25°,
m_H = 3, f_T = 0.5): over θ (figs 6, 8, 9, 13, 15), over m_H (figs 10, 11, 14, 16) and over
f_T (fig 17).  No plotting here.
"""

from __future__ import annotations

import itertools

import xarray as xr

#: attribute of a mixture's fields file for each parameter of the mixture sweeps
SWEEP_ATTRIBUTES = {"theta_deg": "theta_deg", "mass_ratio": "mass_ratio",
                    "heavy_fraction": "heavy_fraction_total"}


def _point(ds) -> tuple[float, float, float]:
    """(θ, m_H, f_T) of a mixture case, from its fields' attributes."""
    return tuple(float(ds.attrs[attr]) for attr in SWEEP_ATTRIBUTES.values())


def sweep_groups(datasets, sweeps) -> dict[str, list[xr.Dataset]]:
    """Mixture cases of the scene's sweeps over θ, m_H and f_T (module docstring).

    ``sweeps`` are the scene's ``studies.mixture.sweeps`` blocks.  The sweep over a
    parameter is the union of the blocks in which that parameter takes several values and
    the other two one value each; a scene without such a block shows, for that parameter,
    all its cases.  Cases are matched to sweep points by their fields' attributes; each group
    is sorted by the parameter it varies.  Keys: ``theta_deg``, ``mass_ratio``,
    ``heavy_fraction_total`` (the attribute names).
    """
    groups = {}
    for key, attr in SWEEP_ATTRIBUTES.items():
        others = [k for k in SWEEP_ATTRIBUTES if k != key]
        points = set()
        for block in sweeps:
            if len(block[key]) > 1 and all(len(block[k]) == 1 for k in others):
                points.update(tuple(float(v) for v in p) for p in itertools.product(
                    *(block[k] for k in SWEEP_ATTRIBUTES)))
        members = [ds for ds in datasets if not points or _point(ds) in points]
        groups[attr] = sorted(members, key=lambda ds: float(ds.attrs[attr]))
    return groups


def reference_case(datasets, sweeps):
    """The case common to the scene's sweeps (the paper's θ = 25°, m_H = 3, f_T = 0.5), or the
    middle case of the θ sweep where the sweeps share no case."""
    groups = sweep_groups(datasets, sweeps)
    common = set.intersection(*({id(ds) for ds in group} for group in groups.values()))
    for ds in groups["theta_deg"]:
        if id(ds) in common:
            return ds
    return groups["theta_deg"][len(groups["theta_deg"]) // 2] if groups["theta_deg"] else None
