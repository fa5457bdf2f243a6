"""The LAMMPS input fragments of the campaign (``*.lmp``: plain LAMMPS input with ``${name}``
placeholders, each with a comment saying what it does).  This file only makes the folder the
package data ``analysis.lammps_inputs`` (pyproject.toml), so that an installed package finds
the fragments; :mod:`analysis.dem.fragments` reads and fills them."""
