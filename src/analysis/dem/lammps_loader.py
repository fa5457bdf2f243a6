"""Import LAMMPS' Python module reliably from a pip-installed ``lammps[mpi]`` wheel.

The wheel's ``liblammps.so`` links against ``libmpi.so.12`` which the ``mpich`` wheel puts in
``<prefix>/lib``; the dynamic loader does not look there, so we load it first with
``RTLD_GLOBAL``.  :func:`new_lammps` then returns a ``lammps.lammps`` instance (on
``MPI.COMM_WORLD`` when running under ``mpiexec``) after checking that the GRANULAR package
is present.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

REQUIRED_PACKAGES = ("GRANULAR",)
_MPI_LOADED = False


class LammpsUnavailableError(RuntimeError):
    """LAMMPS (or one of the packages this project needs) cannot be used."""


def _candidate_mpi_libraries():
    seen = set()
    for prefix in (sys.prefix, sys.base_prefix, os.environ.get("VIRTUAL_ENV", "")):
        if prefix:
            path = Path(prefix) / "lib" / "libmpi.so.12"
            if path not in seen:
                seen.add(path)
                yield path


def load_mpi_library() -> Path | None:
    """Load ``libmpi.so.12`` globally so that ``liblammps.so`` can resolve it.

    Returns the path loaded, or ``None`` when no such file exists (then the system loader
    must find MPI on its own, e.g. through ``LD_LIBRARY_PATH``).
    """
    global _MPI_LOADED
    for path in _candidate_mpi_libraries():
        if path.exists():
            if not _MPI_LOADED:
                ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
                _MPI_LOADED = True
            return path
    return None


def import_lammps():
    """Return the ``lammps`` module after loading MPI; raise a clear error if impossible."""
    load_mpi_library()
    try:
        import lammps
    except ImportError as error:  # pragma: no cover - depends on the installation
        raise LammpsUnavailableError(
            "cannot import the LAMMPS Python module; install the project with "
            "`pip install -e .` (it pulls the 'lammps[mpi]' wheel). Original error: "
            f"{error}"
        ) from error
    return lammps


def mpi_communicator():
    """``MPI.COMM_WORLD`` when mpi4py is importable and more than one rank runs, else None."""
    try:
        from mpi4py import MPI
    except ImportError:
        return None
    comm = MPI.COMM_WORLD
    return comm if comm.Get_size() > 1 else None


#: when set (to anything), :func:`new_lammps` refuses to start LAMMPS: tests/conftest.py sets
#: it for every test not marked ``slow``, so that the fast subset provably runs no LAMMPS
FORBID_VARIABLE = "GRANULAR_FORBID_LAMMPS"


class LammpsForbiddenError(RuntimeError):
    """LAMMPS was started where :data:`FORBID_VARIABLE` forbids it."""


def new_lammps(log_file: str | os.PathLike | None = None, screen: bool = False, comm=None):
    """Create a LAMMPS instance in ``units lj`` ready for granular input.

    Parameters
    ----------
    log_file : path or None
        LAMMPS' own log (``-log``); ``None`` disables it.
    screen : bool
        Echo LAMMPS output to the terminal.
    comm : mpi4py communicator or None
        Defaults to ``MPI.COMM_WORLD`` when running on several ranks.
    """
    if os.environ.get(FORBID_VARIABLE):
        raise LammpsForbiddenError(
            f"LAMMPS was started with {FORBID_VARIABLE} set: the test suite sets it for tests "
            "not marked `slow` (pytest -m 'not slow' is the subset that never runs LAMMPS)")
    lammps = import_lammps()
    args = ["-nocite", "-log", str(log_file) if log_file else "none"]
    if not screen:
        args += ["-screen", "none"]
    if comm is None:
        comm = mpi_communicator()
    lmp = lammps.lammps(cmdargs=args, comm=comm) if comm is not None else lammps.lammps(cmdargs=args)
    missing = [pkg for pkg in REQUIRED_PACKAGES if not lmp.has_package(pkg)]
    if missing:
        version = lmp.version()
        lmp.close()
        raise LammpsUnavailableError(
            f"this LAMMPS build (version {version}) lacks the package(s) {', '.join(missing)}; "
            "the PyPI wheel 'lammps[mpi]>=2025.7.22' includes GRANULAR"
        )
    return lmp
