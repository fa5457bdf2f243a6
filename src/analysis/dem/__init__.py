"""DEM side of the campaign: the only subpackage that imports LAMMPS.

* :mod:`analysis.dem.lammps_loader` finds the MPI library of the pip ``mpich`` wheel and
  imports the ``lammps`` Python module, checking that the GRANULAR package is compiled in.
* :mod:`analysis.dem.fragments` fills the commented LAMMPS fragments of
  ``lammps_inputs/`` (the package data analysis.lammps_inputs); :mod:`analysis.dem.extract` reads LAMMPS
  data into numpy.
* :mod:`analysis.dem.base` generates the rough base (random close packing, §2).
* One chute-flow case: :mod:`analysis.dem.case` defines it (geometry, species, protocol and
  its step counts), :mod:`analysis.dem.layer` builds the layer, :mod:`analysis.dem.chute`
  drives it phase by phase (spin-up, equilibration, production), :mod:`analysis.dem.tracers`
  runs the tracer protocol, :mod:`analysis.dem.guards` stops an unphysical run and
  :mod:`analysis.dem.inventory` one whose species are not the configured ones,
  :mod:`analysis.dem.resumable` and :mod:`analysis.dem.checkpoint` make it stoppable and
  resumable (:mod:`analysis.dem.faults`: stops, kills and stalls at a chosen step, for the
  resume tests), :mod:`analysis.dem.output` assembles its fields file.
* :mod:`analysis.dem.bracket` runs a mixture as a bracket of two starts;
  :mod:`analysis.dem.run` is what the workflow's simulate rules call (:mod:`analysis.dem.cli`).
* :mod:`analysis.dem.collisions` and :mod:`analysis.dem.stability`: two-sphere tests of the
  contact model and the numerical stability study (its figure and page:
  :mod:`analysis.report.stability`).
"""
