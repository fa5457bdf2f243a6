"""Figures of the report, one module per stage, drawn from the NetCDF outputs alone (no
LAMMPS): analogues of the paper's figures 3–17 and tables 3–4, and the error-against-run-time
plots.  Each ``plot_*`` function writes one PNG and returns its path.

* :mod:`.common`       style, labels, panels, case labels, the profile plot, saving;
* :mod:`.base_flow`    fig 3 (base flows) and tables 3–4 (buoyancy);
* :mod:`.drag`         figs 4–5 (tracer drag, c against φ);
* :mod:`.diffusion`    figs 7, 8, 12 (mean square displacement, D(y), D against γ̇);
* :mod:`.mixtures`     figs 6, 9–11, 13–14 (profiles, effective temperature, segregation check);
* :mod:`.prediction`   figs 15–17 (predictor against DEM) and the segregation transient;
* :mod:`.error_against_run_time`  error against run time.

The profile figures take the scene's ``analysis.surface_ratio`` (keyword ``surface_ratio``):
bins above that free surface are not drawn.  The mixture cases of each sweep come from
:func:`analysis.report.sweeps.sweep_groups`.
"""

import matplotlib

# no display: every figure is written to a file (set before any module imports pyplot)
matplotlib.use("Agg")
