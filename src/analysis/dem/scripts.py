"""Fill the commented LAMMPS fragments of ``lammps_inputs/`` with case parameters.

Fragments are plain LAMMPS input with ``${name}`` placeholders; :func:`render` substitutes
them (every placeholder must be given, so a typo fails loudly) and returns the text, which
the driver feeds to LAMMPS with ``commands_string``.
"""

from __future__ import annotations

import os
import string

import numpy as np
from pathlib import Path


def inputs_directory() -> Path:
    """``lammps_inputs/`` of the project (override with $GRANSEG_LAMMPS_INPUTS)."""
    override = os.environ.get("GRANSEG_LAMMPS_INPUTS")
    if override:
        return Path(override)
    return Path(__file__).resolve().parents[3] / "lammps_inputs"


def format_value(value) -> str:
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def render(fragment: str, **values) -> str:
    """Text of ``lammps_inputs/<fragment>.lmp`` with ``${name}`` replaced by ``values``."""
    path = inputs_directory() / f"{fragment}.lmp"
    if not path.exists():
        raise FileNotFoundError(f"LAMMPS fragment {path} not found")
    template = string.Template(path.read_text())
    try:
        return template.substitute({k: format_value(v) for k, v in values.items()})
    except KeyError as missing:
        raise KeyError(f"fragment {fragment}.lmp needs a value for {missing}") from None
