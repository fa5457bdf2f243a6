"""DEM side of the campaign: the only subpackage that imports LAMMPS.

* :mod:`analysis.dem.lammps_loader` finds the MPI library of the pip ``mpich`` wheel and
  imports the ``lammps`` Python module, checking that the GRANULAR package is compiled in.
* :mod:`analysis.dem.scripts` fills the commented LAMMPS fragments in ``lammps_inputs/``.
* :mod:`analysis.dem.base` generates the rough base (random close packing, §2).
* :mod:`analysis.dem.chute` runs one chute-flow case (spin-up, steady-state detection,
  production averaging) and returns the per-bin samples.
* :mod:`analysis.dem.collisions` runs two-sphere tests of the contact model.
"""
