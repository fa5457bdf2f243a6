"""Checkpoints of a running DEM case: LAMMPS' restart file and the driver's state, as data.

A checkpoint directory holds one generation *g* of three files:

``state-<g>.restart``
    LAMMPS' ``write_restart`` (positions, velocities, masses, contact history, time step).
``state-<g>.npz``
    every numpy array of the driver's state (accumulators, samples), read back with
    ``allow_pickle=False``.
``state.json``
    the commit point: format name and version, the case fingerprint, the generation, the
    sha256 of the two files above and the driver's state as a JSON tree in which arrays
    are references into the npz file, plus the sha256 of that tree itself.

Nothing in the three files can carry code: JSON and npz hold only numbers, strings and
the few classes of :data:`STATE_CLASSES`, rebuilt by setting their attributes.  Files are
written under temporary names and renamed into place, the restart and npz files first and
``state.json`` last, so a crash at any moment leaves either the previous checkpoint or the
new one.  On load every check (JSON syntax, format, version, fingerprint, checksums, npz
readability) must pass; a checkpoint that fails one is reported in the log, naming the
file and the reason, and the case starts over from its beginning, which gives the same
result, so a bad checkpoint costs time but never a wrong output or a case that fails for
good.  A damaged one is deleted; a sound one of other case parameters is set aside.

The case a checkpoint belongs to is its case's attributes (:func:`case_fingerprint`, their
hash, and since 2026-12-25 the attributes themselves in ``state.json``).  Some attributes
are computed (a targeted start's Δy/ȳ comes out of the continuum predictor and a
least-squares line), and another numpy or scipy build moves them by an ULP: the hash then
differs for the very same case.  So a checkpoint resumes when its stored attributes equal
the case's, floats within :data:`ATTRIBUTE_RTOL` (:func:`differing_attributes`); one that
holds only the hash resumes when the hash is that of the case's attributes with one float
moved by at most :data:`LEGACY_ULPS` ULP (:func:`round_off_match`; on 2026-12-25 a new
virtual environment moved θ 22°'s target Δy/ȳ by one ULP and the 105 segments of its pack
were discarded).  Only one float is moved at a time: were a build to move two (the time
step follows from the collision time), the checkpoint would be set aside, never wrongly
resumed.  A checkpoint of other case parameters is never deleted: it is set aside under
``abandoned/`` (:func:`set_aside_directory`), named in the log, and the case starts over.

A bracket that ends at its equilibration cap without a verdict keeps the checkpoint of its
cap (:meth:`Checkpointer.keep_continuation`: a copy of the committed generation in the
sibling folder ``<directory>.at_cap``, written before the production): once the outputs are
written and the case's checkpoints are removed, :func:`restore_continuation` moves it into
place, so the finished, uncertified case can be packed and continued past its cap
(``extend_equilibration``) from the state at the cap.

A *staged* checkpoint (:meth:`Checkpointer.stage`) is written except for ``state.json``: it
is the state at the start of an equilibration segment or production block, kept so that a
stop on a signal part-way through the segment or block can commit it (the averaging fixes
of LAMMPS cannot be saved mid-window) and the rerun repeats that segment or block.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import math
import shutil
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.core.files import atomic_path, write_bytes_atomic
from analysis.fields.msd import MSDByStartingBin
from analysis.fields.profiles import ContactForceAccumulator, FluctuationAccumulator

LOG = logging.getLogger(__name__)

#: name written into every state.json: a file of another kind is refused
FORMAT = "analysis.dem.checkpoint"
#: bump when the layout of the state changes; a checkpoint of another version is discarded
FORMAT_VERSION = 1
#: classes whose instances may appear in the state (rebuilt from their attributes)
STATE_CLASSES = {cls.__name__: cls for cls in (
    MSDByStartingBin, FluctuationAccumulator, ContactForceAccumulator)}
#: bytes read at a time when hashing a file (restart files reach hundreds of MB)
HASH_BLOCK_BYTES = 1 << 20
#: the driver state of checkpoints written before this format: a pickle, never loaded
LEGACY_PICKLE = "state.pkl"
#: the commit point of a checkpoint folder
STATE_FILE = "state.json"


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used, with the file and the reason; ``other_case``:
    it is sound but written for other case parameters (it is set aside, not deleted)."""

    def __init__(self, path, reason: str, other_case: bool = False):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.other_case = Path(path), reason, other_case


#: case attributes a checkpoint may resume across: the equilibration's cap decides only
#: where the segments stop (every segment and verdict before it is the same whatever the
#: cap), so a run stopped before its cap continues past it once the cap is raised
#: (``extend_equilibration`` of a scene)
RESUMABLE_ACROSS = ("protocol_max_equilibration_time",)


#: relative difference below which a float attribute of a checkpoint's case and of the case
#: now are the same parameter: round-off of a computed attribute (1 ULP is 1.1e-16
#: relative), far below any parameter a researcher sets or a start's target (±2 %)
ATTRIBUTE_RTOL = 1e-9
#: ULPs by which one float attribute may have moved for a checkpoint holding only the hash
#: of its case's attributes (written before 2026-12-25) to resume (:func:`round_off_match`)
LEGACY_ULPS = 4
#: suffix of the time stamp of the folder a checkpoint of other case parameters is set
#: aside in (:func:`set_aside_directory`)
SET_ASIDE_SUFFIX = "-other_parameters"
#: the UTC time stamp of a folder moved aside (here and by ``retarget``)
UTC_STAMP = "%Y-%m-%dT%H-%M-%SZ"


def _attributes_sha256(attributes: dict) -> str:
    text = json.dumps(attributes, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def json_attributes(attributes: dict) -> dict:
    """``attributes`` as ``state.json`` stores them (what the fingerprint hashes: JSON, with
    any other type as its ``str``)."""
    return json.loads(json.dumps(attributes, sort_keys=True, default=str))


def _is_float(value) -> bool:
    return isinstance(value, float)


def differing_attributes(stored: dict, current: dict, rtol: float = ATTRIBUTE_RTOL) -> list[str]:
    """Names of the attributes (but :data:`RESUMABLE_ACROSS`) in which the case a checkpoint
    was written for (``stored``) and ``current`` differ: absent from one, unequal (integers,
    a seed, exactly), or floats further apart than ``rtol`` relative (NaN equals NaN)."""
    stored, current = json_attributes(stored), json_attributes(current)
    names = []
    for key in sorted(set(stored) | set(current)):
        if key in RESUMABLE_ACROSS:
            continue
        if key not in stored or key not in current:
            names.append(key)
            continue
        a, b = stored[key], current[key]
        if _is_float(a) and _is_float(b):
            same = (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=rtol,
                                                                     abs_tol=0.0)
        else:
            same = type(a) is type(b) and a == b  # True is not 1
        if not same:
            names.append(key)
    return names


def round_off_match(fingerprint: str, attributes: dict, ulps: int = LEGACY_ULPS):
    """(name, ULPs) of the float attribute which, moved by at most ``ulps`` ULP, makes
    ``attributes`` hash to ``fingerprint`` (with or without :data:`RESUMABLE_ACROSS`: the
    two fingerprints checkpoints have carried); (None, 0) when they hash to it unmoved;
    None when no such move exists.  For checkpoints that hold only the hash."""
    forms = ({k: v for k, v in attributes.items() if k not in RESUMABLE_ACROSS},
             dict(attributes))
    for form in forms:
        if _attributes_sha256(form) == fingerprint:
            return None, 0
    for form in forms:
        for key, value in form.items():
            if not isinstance(value, float) or not math.isfinite(value):
                continue
            for direction in (math.inf, -math.inf):
                moved = float(value)
                for step in range(1, ulps + 1):
                    moved = math.nextafter(moved, direction)
                    if _attributes_sha256({**form, key: moved}) == fingerprint:
                        return key, step if direction > 0 else -step
    return None


def set_aside_directory(directory, clock=time.gmtime) -> Path:
    """Where the checkpoint folder ``directory`` goes when it holds a checkpoint of other case
    parameters: ``results/<scene>/abandoned/<study>/<case>/<UTC time>-other_parameters/<start>``
    for ``results/<scene>/checkpoints/<study>/<case>/<start>`` (beside what ``retarget`` moves
    aside, out of ``checkpoints/``, where a folder means a run in progress), else a sibling
    ``<name>.<UTC time>-other_parameters``; a number is appended if that exists."""
    directory = Path(directory)
    stamp = time.strftime(UTC_STAMP, clock()) + SET_ASIDE_SUFFIX
    parents = list(directory.parents)
    anchor = next((p for p in parents if p.name == "checkpoints"), None)
    if anchor is not None:
        relative = directory.relative_to(anchor)
        folder = anchor.parent / "abandoned" / relative.parent

        def candidate(tag):
            return folder / tag / relative.name
    else:
        def candidate(tag):
            return directory.with_name(f"{directory.name}.{tag}")
    target, number = candidate(stamp), 1
    while target.exists() or continuation_directory(target).exists():
        number += 1
        target = candidate(f"{stamp}-{number}")
    return target


def case_fingerprint(case) -> str:
    """Hash of every parameter of a case (its ``attributes()``) but its equilibration cap
    (:data:`RESUMABLE_ACROSS`): a checkpoint only resumes the very same case, for as long
    as its equilibration is allowed to run."""
    return _attributes_sha256({k: v for k, v in case.attributes().items()
                               if k not in RESUMABLE_ACROSS})


def legacy_case_fingerprint(case) -> str:
    """The fingerprint of checkpoints written before the cap left it: the hash of every
    parameter, the cap included (a pack of that time resumes at its own cap; the next
    checkpoint it writes carries :func:`case_fingerprint`)."""
    return _attributes_sha256(case.attributes())


#: suffix of the folder beside a checkpoint folder that keeps its state at the cap
CONTINUATION_SUFFIX = ".at_cap"


def continuation_directory(directory) -> Path:
    """Where the checkpoint of ``directory`` at its equilibration cap is kept."""
    directory = Path(directory)
    return directory.with_name(directory.name + CONTINUATION_SUFFIX)


def restore_continuation(directory) -> bool:
    """Move the kept checkpoint at the cap (:meth:`Checkpointer.keep_continuation`) into
    ``directory``, replacing what is there; False when none was kept."""
    directory, kept = Path(directory), continuation_directory(directory)
    if not (kept / STATE_FILE).exists():
        return False
    if directory.exists():
        shutil.rmtree(directory)
    kept.rename(directory)
    LOG.info("the checkpoint at the equilibration cap is kept in %s: the case can be "
             "continued past its cap (extend_equilibration)", directory)
    return True


def arrays_file(directory, generation: int) -> Path:
    """The npz file of the arrays of checkpoint ``generation`` in ``directory``."""
    return Path(directory) / f"state-{generation}.npz"


def read_committed_state(directory) -> dict | None:
    """The state last committed in a checkpoint folder, read only (its ``state.json`` and the
    arrays of its generation), None when it holds none.  For a reader beside a running case
    (:mod:`analysis.campaign.progress`): unlike :meth:`Checkpointer.load` it checks nothing
    and never removes the folder."""
    state_file = Path(directory) / STATE_FILE
    if not state_file.exists():
        return None
    document = json.loads(state_file.read_text())
    with np.load(arrays_file(directory, document["generation"])) as npz:
        return decode_state(document["state"], {name: npz[name] for name in npz.files})


def committed_attributes(directory) -> dict | None:
    """The case attributes a checkpoint folder's committed state was written for (its
    ``state.json``), read only; None without a readable ``state.json`` or without stored
    attributes (a checkpoint of before 2026-12-25 holds only their hash)."""
    try:
        stored = json.loads((Path(directory) / STATE_FILE).read_text()).get("attributes")
    except (OSError, ValueError, AttributeError):
        return None
    return stored if isinstance(stored, dict) else None


def file_sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while block := handle.read(HASH_BLOCK_BYTES):
            digest.update(block)
    return digest.hexdigest()


# ------------------------------------------------------------------ state <-> JSON + arrays
def encode_state(value, arrays: dict):
    """JSON-able tree of ``value``; numpy arrays and scalars go into ``arrays`` (name → array).

    Tuples, deques and the classes of :data:`STATE_CLASSES` are tagged so that
    :func:`decode_state` rebuilds them exactly; dict keys must be strings not starting with
    ``__`` (the tags)."""
    if isinstance(value, (np.ndarray, np.generic)):  # first: np.float64 is a float
        array = np.asarray(value)
        if array.dtype.hasobject:
            raise TypeError("object arrays cannot be stored in a checkpoint")
        name = f"a{len(arrays)}"
        arrays[name] = array
        return {"__array__" if isinstance(value, np.ndarray) else "__scalar__": name}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, list):
        return [encode_state(v, arrays) for v in value]
    if isinstance(value, tuple):
        return {"__tuple__": [encode_state(v, arrays) for v in value]}
    if isinstance(value, deque):
        return {"__deque__": [encode_state(v, arrays) for v in value]}
    if isinstance(value, dict):
        for key in value:
            if not isinstance(key, str) or key.startswith("__"):
                raise TypeError(f"checkpoint state key {key!r} is not a plain string")
        return {k: encode_state(v, arrays) for k, v in value.items()}
    name = type(value).__name__
    if STATE_CLASSES.get(name) is type(value):
        return {"__object__": name, "attributes": encode_state(vars(value), arrays)}
    raise TypeError(f"cannot store a {type(value).__qualname__} in a checkpoint")


def decode_state(tree, arrays):
    """Inverse of :func:`encode_state` (``arrays``: the npz file's arrays by name)."""
    if isinstance(tree, list):
        return [decode_state(v, arrays) for v in tree]
    if not isinstance(tree, dict):
        return tree
    if "__array__" in tree:
        return np.array(arrays[tree["__array__"]])
    if "__scalar__" in tree:
        return np.asarray(arrays[tree["__scalar__"]])[()]
    if "__tuple__" in tree:
        return tuple(decode_state(v, arrays) for v in tree["__tuple__"])
    if "__deque__" in tree:
        return deque(decode_state(v, arrays) for v in tree["__deque__"])
    if "__object__" in tree:
        cls = STATE_CLASSES[tree["__object__"]]
        obj = cls.__new__(cls)
        obj.__dict__.update(decode_state(tree["attributes"], arrays))
        return obj
    return {k: decode_state(v, arrays) for k, v in tree.items()}


def _tree_sha256(tree) -> str:
    return hashlib.sha256(json.dumps(tree, sort_keys=True).encode()).hexdigest()


@dataclass
class StagedCheckpoint:
    """A checkpoint on disk but for its ``state.json`` (see :meth:`Checkpointer.stage`)."""

    generation: int
    document: dict | None  # the state.json contents (rank 0; None elsewhere)


class Checkpointer:
    """Writes and reads the checkpoints of one case in ``directory`` (see the module)."""

    def __init__(self, directory, fingerprint: str, comm=None, accepted=(), attributes=None):
        self.directory = Path(directory)
        self.fingerprint = fingerprint
        #: older fingerprints of the same case that a checkpoint may carry (it is loaded;
        #: what is written carries ``fingerprint``)
        self.accepted = {fingerprint, *accepted}
        #: the case's attributes (``case.attributes()``), written into state.json and
        #: compared with a checkpoint's whose fingerprint differs (None: the fingerprint
        #: alone decides)
        self.attributes = None if attributes is None else json_attributes(attributes)
        self.comm = comm
        self.rank = 0 if comm is None else comm.Get_rank()

    @property
    def state_file(self) -> Path:
        return self.directory / STATE_FILE

    def restart_path(self, generation: int) -> Path:
        return self.directory / f"state-{generation}.restart"

    def arrays_path(self, generation: int) -> Path:
        return arrays_file(self.directory, generation)

    # ----------------------------------------------------------------- reading
    def load(self) -> dict | None:
        """The saved state (with ``generation``), or None: no checkpoint, or one that failed
        a check and was discarded, or set aside when it is of other case parameters (logged
        with the file and the reason).  Rank 0 reads and
        checks; every rank gets the same answer."""
        state, problem = None, None
        if self.rank == 0:
            try:
                state = self._read()
            except CheckpointError as error:
                problem = (str(error), error.other_case)
        if self.comm is not None:
            state, problem = self.comm.bcast((state, problem), root=0)
        if problem is not None:
            reason, other_case = problem
            if other_case:
                self.set_aside(reason)
            else:
                if self.rank == 0:
                    LOG.warning("checkpoint discarded, the case starts over: %s (the whole "
                                "folder %s is removed)", reason, self.directory)
                self.clear()
        return state

    def set_aside(self, reason: str) -> Path | None:
        """Move the checkpoint folder, and the one it kept at its cap, to
        :func:`set_aside_directory` (rank 0; the others wait): a sound checkpoint of other
        case parameters is kept, never deleted; its copy at the cap must not be restored
        into the new run's folder either."""
        target = None
        if self.rank == 0:
            target = set_aside_directory(self.directory)
            target.parent.mkdir(parents=True, exist_ok=True)
            kept = continuation_directory(self.directory)
            self.directory.rename(target)
            if kept.exists():
                kept.rename(continuation_directory(target))
            LOG.warning("checkpoint set aside, the case starts over: %s; the checkpoint is "
                        "kept in %s (move it back to %s to resume it under the case it was "
                        "written for)", reason, target, self.directory)
        if self.comm is not None:
            self.comm.Barrier()
        return target

    def _read(self) -> dict | None:
        path = self.state_file
        legacy = self.directory / LEGACY_PICKLE
        if legacy.exists() and not path.exists():
            raise CheckpointError(legacy, "a pickle written by an older version of the driver; "
                                          "pickles are never loaded (they can run code)")
        if not path.exists():
            return None
        try:
            document = json.loads(path.read_bytes())
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise CheckpointError(path, f"not valid JSON ({error}): truncated or "
                                        "overwritten") from error
        if not isinstance(document, dict) or document.get("format") != FORMAT:
            raise CheckpointError(path, f"not a checkpoint of {FORMAT}")
        if document.get("version") != FORMAT_VERSION:
            raise CheckpointError(path, f"format version {document.get('version')!r}, this "
                                        f"driver reads version {FORMAT_VERSION}")
        if document.get("fingerprint") not in self.accepted:
            self._check_same_case(path, document)
        tree = document.get("state")
        if document.get("state_sha256") != _tree_sha256(tree):
            raise CheckpointError(path, "checksum of the state does not match: damaged")
        generation = document.get("generation")
        if not isinstance(generation, int):
            raise CheckpointError(path, f"generation {generation!r} is not a number")
        for file, key in ((self.restart_path(generation), "restart_sha256"),
                          (self.arrays_path(generation), "arrays_sha256")):
            if not file.exists():
                raise CheckpointError(file, "missing")
            if file_sha256(file) != document.get(key):
                raise CheckpointError(file, "checksum does not match state.json: truncated "
                                            "or overwritten")
        try:
            with np.load(self.arrays_path(generation), allow_pickle=False) as npz:
                arrays = {name: npz[name] for name in npz.files}
            state = decode_state(tree, arrays)
        except (OSError, ValueError, KeyError) as error:
            raise CheckpointError(self.arrays_path(generation), f"unreadable ({error})") from error
        state["generation"] = generation
        for stale in self._generation_files(exclude={generation}):
            stale.unlink()  # staged after this checkpoint and never committed
        return state

    def _check_same_case(self, path: Path, document: dict) -> None:
        """Accept a checkpoint whose fingerprint is not the case's when its case is this one
        up to round-off (see the module); else raise :class:`CheckpointError` naming what
        differs."""
        if self.attributes is None:
            raise CheckpointError(path, "written for other case parameters", other_case=True)
        stored = document.get("attributes")
        if isinstance(stored, dict):
            differing = differing_attributes(stored, self.attributes)
            if differing:
                shown = "; ".join(f"{k} {stored.get(k, '(absent)')!r} -> "
                                  f"{self.attributes.get(k, '(absent)')!r}"
                                  for k in differing[:6])
                more = f" and {len(differing) - 6} more" if len(differing) > 6 else ""
                raise CheckpointError(path, f"written for other case parameters: {shown}{more}",
                                      other_case=True)
            LOG.info("%s: the case's attributes equal the checkpoint's within %g relative "
                     "(the fingerprint differs by round-off); resuming", path, ATTRIBUTE_RTOL)
            return
        match = round_off_match(str(document.get("fingerprint")), self.attributes)
        if match is None:
            raise CheckpointError(path, "written for other case parameters (it holds only "
                                        "their hash, which is not this case's with any float "
                                        f"moved by up to {LEGACY_ULPS} ULP)", other_case=True)
        LOG.info("%s: the fingerprint is this case's with %s moved by %+d ULP (round-off of "
                 "another numerical build); resuming", path, *match)

    # ----------------------------------------------------------------- writing
    def stage(self, lmp, state: dict) -> StagedCheckpoint:
        """Write the restart and npz files of the next generation (collective: every rank
        calls it); the state is encoded now, so later changes to ``state`` do not touch it."""
        generation = state.get("generation", 0) + 1
        if self.rank == 0:
            self.directory.mkdir(parents=True, exist_ok=True)
            for stale in self._generation_files(exclude={self._committed_generation()}):
                stale.unlink()  # an earlier staged one that was never committed
        if self.comm is not None:
            self.comm.Barrier()  # the folder exists before LAMMPS writes into it
        restart = self.restart_path(generation)
        with atomic_path(restart, commit=self.rank == 0, unique=False) as tmp:
            lmp.command(f"write_restart {tmp}")  # collective: one name on every rank
        if self.rank != 0:
            return StagedCheckpoint(generation, None)
        arrays: dict = {}
        tree = encode_state({k: v for k, v in state.items() if k != "generation"}, arrays)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        write_bytes_atomic(self.arrays_path(generation), buffer.getvalue(), sync=True)
        document = {
            "format": FORMAT, "version": FORMAT_VERSION, "fingerprint": self.fingerprint,
            "generation": generation, "restart_sha256": file_sha256(restart),
            "arrays_sha256": hashlib.sha256(buffer.getvalue()).hexdigest(),
            "state_sha256": _tree_sha256(tree), "state": tree,
        }
        if self.attributes is not None:
            document["attributes"] = self.attributes
        return StagedCheckpoint(generation, document)

    def commit(self, staged: StagedCheckpoint, state: dict | None = None) -> None:
        """Make ``staged`` the checkpoint (write state.json, remove the older generation);
        ``state``, if given, gets the new generation number."""
        if state is not None:
            state["generation"] = staged.generation
        if self.rank != 0:
            return
        write_bytes_atomic(self.state_file, json.dumps(staged.document).encode(), sync=True)
        for old in self._generation_files(exclude={staged.generation}):
            old.unlink()
        LOG.info("checkpoint %d written to %s", staged.generation, self.directory)

    def save(self, lmp, state: dict) -> None:
        """Stage and commit a checkpoint of ``state`` (collective)."""
        self.commit(self.stage(lmp, state), state)

    def _committed_generation(self) -> int | None:
        try:
            return json.loads(self.state_file.read_bytes())["generation"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def _generation_files(self, exclude: set) -> list[Path]:
        keep = {f"state-{g}" for g in exclude}
        return [path for path in self.directory.glob("state-*")
                if path.name.split(".")[0] not in keep]

    def keep_continuation(self) -> Path:
        """Copy the committed checkpoint (state.json and its generation's files) to
        :func:`continuation_directory` (rank 0; the others wait), replacing an older copy:
        the state at the cap of a case that ends there without a verdict."""
        target = continuation_directory(self.directory)
        if self.rank == 0:
            generation = self._committed_generation()
            if generation is None:
                raise CheckpointError(self.state_file, "no committed checkpoint to keep")
            staging = target.with_name(target.name + ".partial")
            shutil.rmtree(staging, ignore_errors=True)
            staging.mkdir(parents=True)
            for path in (self.restart_path(generation), self.arrays_path(generation),
                         self.state_file):  # state.json last: the copy's commit point
                shutil.copy2(path, staging / path.name)
            if target.exists():
                shutil.rmtree(target)
            staging.rename(target)
        if self.comm is not None:
            self.comm.Barrier()
        return target

    def clear(self) -> None:
        """Remove the checkpoint folder (rank 0; the others wait for it)."""
        if self.rank == 0 and self.directory.exists():
            shutil.rmtree(self.directory)
        if self.comm is not None:
            self.comm.Barrier()
