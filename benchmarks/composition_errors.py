"""Do the correlated f(y) errors hold in the nearly pure layers?  The two starts of each
certified bracket, bin by bin (issue 33; :mod:`analysis.fields.steady_errors`).

A certified mixture's fields keep each start's segment series of f(y)
(``bracket_heavy_fraction``, start × segment × y).  For every bulk bin (3 ≤ y ≤ 23 d) and
each start, the mean of the last w = 10 segments (the production window) and its error from
:func:`analysis.fields.steady_errors.window_mean_error` over the start's last 100 segments —
the error the comparison gives f.  If both starts sample one steady state and the error is
right,

    z = (m_A − m_B) / (σ_A² + σ_B²)^½

has RMS ≈ 1 (about 1.2 for the window errors' measured 65 % coverage at a = 0.5).  The bins
are grouped by the two starts' mean f into the pure heavy layer (f ≥ 0.9), the mixed zone and
the pure light layer (f ≤ 0.1), the groups of :mod:`analysis.comparison.flow_misses`; the
script prints each mixture's z per bin, and per group the RMS z, the fraction with |z| ≤ 1
and with |z| > 3, and the bins beyond |z| = 4 with their means and errors.

The test is biased toward agreement (a pair certifies only once its profiles agree,
``bracket_profile_z``), so a group whose RMS z exceeds the mixed zone's says its errors are
too small at least by that ratio.  Between two *runs* of one case (not two starts) the
comparison is the README's "two runs compared" paragraphs.

    python benchmarks/composition_errors.py [mixtures folder ...; default reference_mixtures/mixture]

(a folder holds ``<case>/fields.nc``; a superseded run can be read from git, e.g.
``git show 0af02ab:reference_mixtures/mixture/theta26_mH3_fT0.5/fields.nc``, the first 26°
run, or ``8dbf4c5:…/theta25_mH3_fT0.25/fields.nc`` and ``8dbf4c5:…/theta25_mH3_fT0.5/fields.nc``,
the first f_T 0.25 and canonical runs.)

Results: docs/known_discrepancies.md ("Where the f misses lie").
"""

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.comparison.flow_misses import COMPOSITION_GROUPS, composition_members
from analysis.fields.steady_errors import INEFFICIENCY_SPAN, MINIMUM_SEGMENTS, window_mean_error

WINDOW = 10
BULK = (3.0, 23.0)


def start_differences(ds: xr.Dataset):
    """(y, mean f of the two starts, z) per bulk bin where both starts give an error > 0."""
    f = ds["bracket_heavy_fraction"].transpose("start", "bracket_segment", "y").values
    rows = []
    for j, y in enumerate(ds["y"].values):
        if not BULK[0] <= y <= BULK[1]:
            continue
        means, errors = [], []
        for start in range(f.shape[0]):
            x = f[start, :, j]
            x = x[np.isfinite(x)]
            if x.size < MINIMUM_SEGMENTS:
                break
            means.append(x[-WINDOW:].mean())
            errors.append(window_mean_error(x, WINDOW, INEFFICIENCY_SPAN, MINIMUM_SEGMENTS)[0])
        if len(means) < 2 or not np.all(np.isfinite(errors)):
            continue
        sigma = math.hypot(errors[0], errors[1])
        if sigma > 0:
            rows.append((float(y), 0.5 * (means[0] + means[1]), (means[0] - means[1]) / sigma,
                         means, errors))
    return rows


def group_of(f: float) -> str:
    (name,) = [name for (name, _), member in zip(COMPOSITION_GROUPS, composition_members(f))
               if member]
    return name


def main(folders: list[Path]) -> None:
    groups = {name: [] for name, _ in COMPOSITION_GROUPS}
    outliers = []
    for path in sorted(p for folder in folders for p in folder.glob("*/fields.nc")):
        ds = xr.load_dataset(path)
        if "bracket_heavy_fraction" not in ds or ds.attrs.get("steady_state_status") != "steady":
            continue
        rows = start_differences(ds)
        case = path.parent.name
        print(f"{case} ({ds.sizes['bracket_segment']} segments): "
              + " ".join(f"{y:g}:{z:+.1f}" for y, _, z, _, _ in rows))
        for y, f, z, means, errors in rows:
            groups[group_of(f)].append(z)
            if abs(z) > 4:
                outliers.append(f"  {case} y = {y:g} d: f {means[0]:.4f} ± {errors[0]:.4f} and "
                                f"{means[1]:.4f} ± {errors[1]:.4f} (z {z:+.1f})")
    for (name, rule), z in ((g, np.array(groups[g[0]])) for g in COMPOSITION_GROUPS):
        if z.size:
            print(f"{name} ({rule}): {z.size} bins, RMS z {np.sqrt(np.mean(z ** 2)):.2f}, "
                  f"|z| ≤ 1 {np.mean(np.abs(z) <= 1):.2f}, |z| > 3 {np.mean(np.abs(z) > 3):.2f}")
    print("\n".join(outliers) if outliers else "no bin beyond |z| = 4")


if __name__ == "__main__":
    warnings.simplefilter("ignore", RuntimeWarning)
    main([Path(a) for a in sys.argv[1:]] or [Path("reference_mixtures/mixture")])
