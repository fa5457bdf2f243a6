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


def _block_points(block) -> list[tuple[float, float, float]]:
    """Every (θ, m_H, f_T) of one sweeps block, in the order listed."""
    return [tuple(float(v) for v in p)
            for p in itertools.product(*(block[k] for k in SWEEP_ATTRIBUTES))]


def sweep_centre(sweeps) -> tuple[float, float, float] | None:
    """The point the scene's sweeps run through: for each of θ, m_H and f_T the value most
    of the scene's distinct sweep points share (ties: the one listed first).  The paper's
    three sweeps (figs 15-17) give its θ = 25°, m_H = 3, f_T = 0.5.  ``None`` without points.
    """
    points = list(dict.fromkeys(p for block in sweeps for p in _block_points(block)))
    if not points:
        return None
    centre = []
    for i in range(len(SWEEP_ATTRIBUTES)):
        values = [p[i] for p in points]
        centre.append(max(dict.fromkeys(values), key=values.count))
    return tuple(centre)


def sweep_groups(datasets, sweeps) -> dict[str, list[xr.Dataset]]:
    """Mixture cases of the scene's sweeps over θ, m_H and f_T (module docstring).

    ``sweeps`` are the scene's ``studies.mixture.sweeps`` blocks.  The sweep over a
    parameter is the union of the blocks in which that parameter takes several values and
    the other two one value each.  A scene without such a block (e.g. one that adds its
    sweep points one block at a time) shows, for that parameter, the cases on the line
    through the scene's centre: those whose other two parameters take the centre's values
    (:func:`sweep_centre`).  Cases are matched to sweep points by their fields' attributes;
    each group is sorted by the parameter it varies.  Keys: ``theta_deg``, ``mass_ratio``,
    ``heavy_fraction_total`` (the attribute names).
    """
    centre = sweep_centre(sweeps)
    groups = {}
    for index, (key, attr) in enumerate(SWEEP_ATTRIBUTES.items()):
        others = [k for k in SWEEP_ATTRIBUTES if k != key]
        points = set()
        for block in sweeps:
            if len(block[key]) > 1 and all(len(block[k]) == 1 for k in others):
                points.update(_block_points(block))
        if points:
            members = [ds for ds in datasets if _point(ds) in points]
        else:
            members = [ds for ds in datasets
                       if centre is None or all(value == centre[i] for i, value
                                                in enumerate(_point(ds)) if i != index)]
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
