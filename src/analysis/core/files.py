"""Writing an output so that it is either complete or absent.

Every output of the campaign (fields and fits files, tables, figures, checkpoints, restart
files, the calibration cache) is written to a temporary name beside its final path and
renamed onto it only once it is complete (``os.replace`` is atomic on one file system): a
run killed part-way leaves no file that looks finished, and a reader never sees half a file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path, commit: bool = True, unique: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path`` (hidden, same suffix, so that writers that infer the
    format from it still work), renamed onto ``path`` when the block ends without error and
    removed when it raises.

    ``commit=False``: the block's file is neither renamed nor removed (an MPI rank other
    than the writing one of a collective write).  ``unique``: the temporary name carries
    the process ID (two processes may write the same output at once); a collective write
    from several ranks needs one name on every rank (``unique=False``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tag = f".tmp-{os.getpid()}" if unique else ".tmp"
    tmp = path.with_name(f".{path.stem}{tag}{path.suffix}")
    try:
        yield tmp
        if commit:
            os.replace(tmp, path)
    except BaseException:
        if commit:
            tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path, text: str) -> None:
    """Write ``text`` to ``path`` (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json_atomic(doc: dict, path) -> None:
    """Write ``doc`` as indented JSON (NaN refused: JSON has none) to ``path`` (see
    :func:`atomic_path`)."""
    write_text_atomic(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


def write_bytes_atomic(path, data: bytes, sync: bool = False) -> None:
    """Write ``data`` to ``path`` (see :func:`atomic_path`); ``sync``: flushed to disk before
    the rename (a checkpoint must survive a crash of the machine)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
            if sync:
                handle.flush()
                os.fsync(handle.fileno())
