"""Analysis and simulation-driver package for the density-segregation campaign.

Reproduces Tripathi & Khakhar (2013), "Density difference-driven segregation in a dense
granular flow", J. Fluid Mech. 717, 643-669.  All quantities are dimensionless with the
scales of table 1 of the paper: mass m_L, length d, time (d/g)^1/2, force m_L g.

The pipeline, stage by stage (each a subpackage; the workflow's rules follow the same order):

1. :mod:`analysis.dem`         simulate: one chute-flow case in LAMMPS (§2) from the
                               fragments of ``lammps_inputs/``; the only subpackage that
                               imports LAMMPS.
2. :mod:`analysis.fields`      the per-bin time-averaged fields of a case, its steady state,
                               its bulk and its ordering.
3. :mod:`analysis.fits`        buoyancy, the drag coefficient c, the diffusivity slope b,
                               T_E/T_K and the segregation check over the finished cases (§4).
4. :mod:`analysis.continuum`   the continuum model of §3: rheology, steady profiles and the
                               time-dependent segregation.
5. :mod:`analysis.comparison`  the continuum prediction against each DEM mixture (§4.3).
6. :mod:`analysis.report`      the headline verdicts, the figures and the HTML report.
7. :mod:`analysis.campaign`    the configuration (scenes and cases), the cost estimate and
                               publishing into ``reference/``.

:mod:`analysis.core` holds what every stage shares (the paper's numbers, the contact model,
the output variables, NetCDF and atomic writes).

Imports go down the layers of :data:`LAYERS` only, never up, and no module imports itself
through a cycle (``tests/test_architecture.py``).  The continuum model sits low because the
DEM draws its warm starts from it; the DEM sits below the fits, which read its outputs from
files, never its code.
"""

__all__ = ["LAYERS", "__version__"]
__version__ = "0.1.0"

#: the subpackages, bottom to top: a module imports only its own subpackage and those below
LAYERS = ("core", "continuum", "fields", "dem", "fits", "comparison", "report", "campaign")
