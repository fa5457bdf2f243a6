"""Fill the commented LAMMPS fragments of ``lammps_inputs/`` with case values.

Every LAMMPS command that defines the model or the protocol (box, contact model, particle
properties, gravity, averaging, the tracer masses) lives in a fragment: plain LAMMPS input
with ``${name}`` placeholders and a comment saying what it does and why.  :func:`render`
substitutes them (every placeholder must be given, so a typo fails loudly) and returns the
text, which the driver feeds to LAMMPS with ``commands_string``.  The driver itself issues
only control commands (``run``, ``reset_timestep``, ``unfix``, ``write_restart``).

The fragments live in ``lammps_inputs/`` at the top of the repository, where a LAMMPS user
looks for them; ``pyproject.toml`` installs that folder as the package data
``analysis.lammps_inputs``, so they are found through :mod:`importlib.resources` in an
editable install as in a wheel.
"""

from __future__ import annotations

import functools
import string
from importlib import resources

import numpy as np

#: the package (data only) that holds the fragments: the repository's lammps_inputs/
INPUTS_PACKAGE = "analysis.lammps_inputs"


@functools.lru_cache(maxsize=None)
def fragment_text(fragment: str) -> str:
    """Text of ``lammps_inputs/<fragment>.lmp`` (read once per process: the tracer protocol
    renders its mass fragment for every tracer of every block)."""
    path = resources.files(INPUTS_PACKAGE).joinpath(f"{fragment}.lmp")
    if not path.is_file():
        raise FileNotFoundError(f"LAMMPS fragment lammps_inputs/{fragment}.lmp not found in "
                                f"the package {INPUTS_PACKAGE}")
    return path.read_text()


def fragment_names() -> list[str]:
    """Names of every fragment shipped with the package."""
    folder = resources.files(INPUTS_PACKAGE)
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".lmp"))


def format_value(value) -> str:
    """A value as LAMMPS reads it back exactly: floats by ``repr`` (17 significant digits)."""
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def render(fragment: str, **values) -> str:
    """Text of ``lammps_inputs/<fragment>.lmp`` with ``${name}`` replaced by ``values``."""
    template = string.Template(fragment_text(fragment))
    try:
        return template.substitute({k: format_value(v) for k, v in values.items()})
    except KeyError as missing:
        raise KeyError(f"fragment {fragment}.lmp needs a value for {missing}") from None
