"""Move a half-run campaign to another checkout: pack its checkpoints and finished outputs,
unpack them in a fresh clone, and run the same Snakemake command there.

A case stopped by a signal (a scheduler's time limit, the end of a session) keeps its
checkpoint in ``results/<scene>/checkpoints/<study>/<case>/`` (:mod:`analysis.dem.resumable`).
:func:`pack` writes one ``.tar.gz`` with

* every checkpoint folder of the scene (what the stopped cases resume from),
* every finished output of the scene (``results/<scene>/``, logs and benchmarks included)
  and the rough bases of ``resources/base/``, in the order of their modification times,
* Snakemake's record of each of those outputs (``.snakemake/metadata/``: the params, code
  and input of the job that wrote it), so that in the new checkout the finished jobs count as
  finished: ``snakemake -n`` schedules only the stopped cases and the rules below them.

:func:`unpack` extracts it into a checkout's working directory (refusing to overwrite a
newer campaign there; ``--merge`` adds it to a campaign of the same commit that is already
running, skipping the files both hold with the same bytes).  The same configuration and code must be on both sides (a clone of
the same commit): Snakemake reruns a job whose params or code changed.

A resumed case is statistically, not bitwise, the case run without a stop
(docs/known_discrepancies.md: LAMMPS' setup after ``read_restart`` changes the round-off).
"""

from __future__ import annotations

import base64
import os
import shutil
import tarfile
import tempfile
import time
from pathlib import Path

#: Snakemake's per-output records, named by the urlsafe base64 of the output's path
METADATA = Path(".snakemake") / "metadata"
#: seconds between consecutive modification times of unpacked files (:func:`unpack`)
MTIME_STEP = 1e-3
#: what a pack holds besides the scene's results
RESOURCES = Path("resources") / "base"


class PackError(RuntimeError):
    """A pack that cannot be written or unpacked as asked."""


def metadata_name(path: Path) -> str:
    """The file name of Snakemake's record of the output ``path`` (relative to the working
    directory)."""
    return base64.urlsafe_b64encode(str(path).encode()).decode()


def packed_files(workdir: Path, scene: str) -> list[Path]:
    """The files (relative to ``workdir``) a pack of ``scene`` holds."""
    workdir = Path(workdir)
    results = workdir / "results" / scene
    if not results.is_dir():
        raise PackError(f"{results} does not exist: nothing of scene {scene!r} has run here")
    files = [p for p in results.rglob("*") if p.is_file()]
    files += [p for p in (workdir / RESOURCES).glob("*") if p.is_file()]
    relative = [p.relative_to(workdir) for p in files]
    records = [METADATA / metadata_name(p) for p in relative]
    return sorted(relative) + sorted(r for r in records if (workdir / r).is_file())


def pack(workdir, scene: str, archive) -> dict:
    """Write ``archive`` (.tar.gz) from the campaign in ``workdir``; return what it holds:
    the checkpointed cases, the number of files and the archive's size in bytes."""
    workdir, archive = Path(workdir), Path(archive)
    files = packed_files(workdir, scene)
    checkpointed = sorted({"/".join(p.parts[3:5]) for p in files
                           if p.parts[:3] == ("results", scene, "checkpoints") and len(p.parts) > 5})
    archive.parent.mkdir(parents=True, exist_ok=True)
    partial = archive.with_name(f".{archive.name}.partial")
    with tarfile.open(partial, "w:gz") as tar:
        for path in files:
            tar.add(workdir / path, arcname=str(path), recursive=False)
    partial.replace(archive)
    return {"scene": scene, "checkpointed_cases": checkpointed, "files": len(files),
            "bytes": archive.stat().st_size}


def _output_of_record(name: str) -> str | None:
    """The output path whose Snakemake record the member ``name`` is (None: not a record)."""
    path = Path(name)
    if path.parent != METADATA:
        return None
    try:
        return base64.urlsafe_b64decode(path.name.encode()).decode()
    except (ValueError, UnicodeDecodeError):
        return None


def unpack(archive, workdir, merge: bool = False) -> list[str]:
    """Extract ``archive`` into ``workdir``; refuses a member that would leave the folder or
    overwrite an existing file.  Returns the names of the members extracted.

    With ``merge`` the pack goes into a checkout that already runs a campaign of the same
    commit (a session that started its next run before restoring the last one's pack): a
    member whose file exists there with the same bytes (the rough base, rebuilt from its
    seed) is skipped, and so is the pack's Snakemake record of such a file (the checkout's
    own record of the same output stays).  Any other member that exists refuses the whole
    unpack before anything is written: a pack still never overwrites a campaign.  The
    packed cases must not be among the running Snakemake's targets (it would rerun an
    output it had scheduled); a file that appears while the pack is put in place undoes it.

    The members' modification times keep their order (a job's output stays newer than its
    input) but are all set from now on, a millisecond apart per distinct time of the pack:
    Snakemake reruns a job whose output is older than its script, and in a fresh clone every
    script was written at checkout time, after the packed outputs."""
    archive, workdir = Path(archive), Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    with tarfile.open(archive, "r:gz") as tar:
        members = tar.getmembers()
        same = set()
        for member in members:
            target = (workdir / member.name).resolve()
            if workdir.resolve() not in target.parents or not member.isfile():
                raise PackError(f"{archive}: member {member.name!r} is not a file inside the "
                                "working directory")
            if not target.exists() or _output_of_record(member.name) is not None:
                continue
            if not merge:
                raise PackError(f"{target} exists: unpack into a fresh checkout (a pack never "
                                "overwrites a campaign), or --merge into one of the same commit")
            if not _same_bytes(tar.extractfile(member), target):
                raise PackError(f"{target} exists and differs from the pack's: a pack never "
                                "overwrites a campaign (nothing was unpacked)")
            same.add(member.name)
        for folder in sorted(_checkpoint_folders(members)):
            own = [p for p in (workdir / folder).rglob("*") if p.is_file()
                   and str(p.relative_to(workdir)) not in same] if (workdir / folder).is_dir() else []
            if own:
                raise PackError(f"{workdir / folder} holds {own[0].name}, not the pack's: a run "
                                "here has its own checkpoint of that start (the next commit of "
                                "either would remove the other's files); nothing was unpacked")
        for member in members:
            output = _output_of_record(member.name)
            if output is None or not (workdir / member.name).exists() or output in same:
                continue
            raise PackError(f"{workdir / member.name} (Snakemake's record of {output}) exists"
                            + ("" if merge else ": unpack into a fresh checkout")
                            + " and its output is not the pack's: nothing was unpacked")
        # decided once, here: a file that appears from now on is not skipped but refused by
        # the exclusive link of _place, which undoes the unpack
        skip = same | {m.name for m in members if _output_of_record(m.name) in same
                       and (workdir / m.name).exists()}
        extract = [m for m in members if m.name not in skip]
        # extracted beside the campaign first, then each file put in place by a link that
        # refuses an existing target: a file that appeared meanwhile (a running job's) or a
        # failure undoes what was placed, so nothing is overwritten or left half-written
        staging = Path(tempfile.mkdtemp(prefix=".unpack-", dir=workdir))
        try:
            tar.extractall(staging, members=extract, filter="data")
            now = time.time()
            rank = {mtime: i for i, mtime in enumerate(sorted({m.mtime for m in extract}))}
            for member in extract:
                stamp = now + MTIME_STEP * rank[member.mtime]
                os.utime(staging / member.name, (stamp, stamp))
            _place(staging, workdir, sorted(extract, key=lambda m: _output_of_record(m.name) is not None))
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return [m.name for m in extract]


def _checkpoint_folders(members) -> set[Path]:
    """The start folders (``results/<scene>/checkpoints/<study>/<case>/<start>``) that the
    members ``members`` hold files of."""
    folders = set()
    for member in members:
        parts = Path(member.name).parts
        if len(parts) > 6 and parts[0] == "results" and parts[2] == "checkpoints":
            folders.add(Path(*parts[:6]))
    return folders


def _same_bytes(packed, target: Path, chunk: int = 1 << 20) -> bool:
    """Whether the file object ``packed`` holds the bytes of ``target`` (read in chunks)."""
    with open(target, "rb") as here:
        while True:
            a, b = packed.read(chunk), here.read(chunk)
            if a != b:
                return False
            if not a:
                return True


def _place(staging: Path, workdir: Path, members) -> None:
    """Move the extracted ``members`` (data files first, Snakemake's records last) from
    ``staging`` into ``workdir``, each only where no file exists; on any failure the files
    already placed are removed again and :class:`PackError` is raised."""
    placed = []
    try:
        for member in members:
            source, target = staging / member.name, workdir / member.name
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.link(source, target)  # FileExistsError where a file appeared meanwhile
            except FileExistsError:
                raise
            except OSError:  # no hard links here: an exclusive copy
                with open(source, "rb") as src, open(target, "xb") as dst:
                    shutil.copyfileobj(src, dst)
                shutil.copystat(source, target)
            placed.append(target)
    except OSError as error:
        for path in placed:
            path.unlink(missing_ok=True)
        raise PackError(f"could not put {error.filename or 'a file'} in place ({error}): "
                        "nothing was unpacked") from error
