"""Analysis and simulation-driver package for the density-segregation campaign.

Reproduces Tripathi & Khakhar (2013), "Density difference-driven segregation in a dense
granular flow", J. Fluid Mech. 717, 643-669.  All quantities are dimensionless with the
scales of table 1 of the paper: mass m_L, length d, time (d/g)^1/2, force m_L g.

Only :mod:`analysis.dem` imports LAMMPS; every other module works on numpy/xarray alone so
stored results can be re-analysed without LAMMPS installed.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
