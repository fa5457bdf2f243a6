"""A pack merged into a checkout that already runs a campaign of the same commit
(``python -m analysis.campaign unpack --merge``): the files both hold with the same bytes
are skipped with their Snakemake records, everything else of the pack is added, and any
file that differs refuses the unpack before anything is written."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from analysis.campaign import pack as pack_module
from analysis.campaign.cli import main
from analysis.campaign.pack import METADATA, PackError, metadata_name, pack, unpack

BASE = Path("resources/base/base_Lx8_Lz8_t1.2_seed2013.npz")
PACKED_FIELDS = Path("results/s/mixture/theta25_mH1.5_fT0.5/fields.nc")
PACKED_CHECKPOINT = Path("results/s/checkpoints/mixture/theta25_mH1.5_fT0.5/targeted_over/state.json")
RUNNING_CHECKPOINT = Path("results/s/checkpoints/mixture/theta22_mH3_fT0.5/targeted_over/state.json")


def _write(root: Path, relative: Path, data: bytes, mtime: float | None = None) -> None:
    path = root / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    if mtime is not None:
        os.utime(path, (mtime, mtime))


def _packed_campaign(tmp_path: Path) -> Path:
    """A pack of a campaign that holds the rough base, one finished case's fields and a
    checkpoint kept at its cap, each with Snakemake's record where it has one."""
    old = tmp_path / "old"
    day = time.time() - 86400
    _write(old, BASE, b"base particles", day)
    _write(old, METADATA / metadata_name(BASE), b'{"rule": "base_packing", "starttime": 1}', day)
    _write(old, PACKED_FIELDS, b"fields at the cap", day + 10)
    _write(old, METADATA / metadata_name(PACKED_FIELDS), b'{"rule": "simulate_mixture"}', day + 10)
    _write(old, PACKED_CHECKPOINT, b'{"phase": "equilibration"}', day + 5)
    archive = tmp_path / "campaign.tar.gz"
    pack(old, "s", archive)
    return archive


def _running_campaign(tmp_path: Path, base: bytes = b"base particles") -> Path:
    """A checkout of the same commit that rebuilt the same base and runs another case."""
    new = tmp_path / "new"
    _write(new, BASE, base)
    _write(new, METADATA / metadata_name(BASE), b'{"rule": "base_packing", "starttime": 2}')
    _write(new, RUNNING_CHECKPOINT, b'{"phase": "equilibration", "segments": 22}')
    return new


def test_a_pack_merges_into_a_running_campaign_of_the_same_commit(tmp_path):
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path)
    with pytest.raises(PackError, match="exists"):  # without --merge: never into a campaign
        unpack(archive, new)
    assert not (new / PACKED_FIELDS).exists()
    before = time.time()
    extracted = unpack(archive, new, merge=True)
    assert sorted(extracted) == sorted(str(p) for p in (
        PACKED_FIELDS, PACKED_CHECKPOINT, METADATA / metadata_name(PACKED_FIELDS)))
    assert (new / PACKED_FIELDS).read_bytes() == b"fields at the cap"
    assert (new / PACKED_CHECKPOINT).read_bytes() == b'{"phase": "equilibration"}'
    # the checkout's own files and records stay as they were
    assert (new / METADATA / metadata_name(BASE)).read_bytes().endswith(b'"starttime": 2}')
    assert (new / RUNNING_CHECKPOINT).read_bytes().endswith(b'"segments": 22}')
    # the merged outputs are newer than the checkout's base (Snakemake must not rerun them),
    # in the pack's order
    fields_time = (new / PACKED_FIELDS).stat().st_mtime
    assert fields_time >= before
    assert fields_time > (new / BASE).stat().st_mtime
    assert fields_time > (new / PACKED_CHECKPOINT).stat().st_mtime
    assert not list(new.glob(".unpack-*"))  # the staging folder is gone
    # once merged, merging again adds nothing (every file is now the pack's)
    assert unpack(archive, new, merge=True) == []


def test_a_differing_file_refuses_the_merge_before_anything_is_written(tmp_path):
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path, base=b"another base")
    with pytest.raises(PackError, match="differs from the pack's"):
        unpack(archive, new, merge=True)
    assert not (new / PACKED_FIELDS).exists() and not (new / PACKED_CHECKPOINT).exists()
    # a record of an output the checkout made itself (not the pack's) refuses too
    other = tmp_path / "other"
    _write(other, METADATA / metadata_name(PACKED_FIELDS), b'{"rule": "simulate_mixture", "own": 1}')
    with pytest.raises(PackError, match="record of"):
        unpack(archive, other, merge=True)
    assert not (other / PACKED_FIELDS).exists()


def test_the_command_line_merges_on_request(tmp_path, capsys):
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path)
    with pytest.raises(SystemExit) as refused:
        main(["unpack", str(archive), "--workdir", str(new)])
    assert refused.value.code == 2 and "--merge" in capsys.readouterr().err
    assert main(["unpack", str(archive), "--workdir", str(new), "--merge"]) == 0
    assert "3 files unpacked" in capsys.readouterr().out
    assert (new / PACKED_FIELDS).exists()


def test_a_file_that_appears_while_the_pack_is_placed_undoes_the_unpack(tmp_path, monkeypatch):
    """A running job writes one of the pack's files after the checks and before it is put in
    place: the unpack refuses, removes what it had placed and overwrites nothing."""
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path)
    link = os.link

    def racing_link(source, target):
        if Path(target).name == "fields.nc":  # placed after the checkpoint (sorted order)
            Path(target).write_bytes(b"written by a running job")
        return link(source, target)

    monkeypatch.setattr(pack_module.os, "link", racing_link)
    with pytest.raises(PackError, match="nothing was unpacked"):
        unpack(archive, new, merge=True)
    assert (new / PACKED_FIELDS).read_bytes() == b"written by a running job"
    assert not (new / PACKED_CHECKPOINT).exists()  # placed before the race, then removed
    assert not (new / METADATA / metadata_name(PACKED_FIELDS)).exists()
    assert not list(new.glob(".unpack-*"))


def test_a_start_the_checkout_already_checkpoints_refuses_the_merge(tmp_path):
    """The pack holds a checkpoint of a start whose folder here holds a file of its own (a
    running start's staged generation): the next commit of either would unlink the other's
    files, so the merge refuses before anything is written."""
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path)
    staged = PACKED_CHECKPOINT.parent / "state-4.npz"
    _write(new, staged, b"a running start's staged arrays")
    with pytest.raises(PackError, match="state-4.npz, not the pack's"):
        unpack(archive, new, merge=True)
    assert not (new / PACKED_FIELDS).exists() and not (new / PACKED_CHECKPOINT).exists()


def test_a_file_that_appears_after_the_checks_is_refused_not_skipped(tmp_path, monkeypatch):
    """A file of the pack that appears between the checks and the extraction (while the
    merge compares bytes) is not silently left out: the placement refuses it and undoes the
    unpack, the pack's record of it included."""
    archive = _packed_campaign(tmp_path)
    new = _running_campaign(tmp_path)
    output_of_record, record = pack_module._output_of_record, str(METADATA / metadata_name(PACKED_FIELDS))

    def late_writer(name):  # first asked of the fields' record after the fields were checked
        if name == record and not (new / PACKED_FIELDS).exists():
            _write(new, PACKED_FIELDS, b"written by a running job meanwhile")
        return output_of_record(name)

    monkeypatch.setattr(pack_module, "_output_of_record", late_writer)
    with pytest.raises(PackError, match="nothing was unpacked"):
        unpack(archive, new, merge=True)
    assert (new / PACKED_FIELDS).read_bytes() == b"written by a running job meanwhile"
    assert not (new / METADATA / metadata_name(PACKED_FIELDS)).exists()
    assert not (new / PACKED_CHECKPOINT).exists()


def test_unpack_creates_a_missing_working_directory(tmp_path):
    archive = _packed_campaign(tmp_path)
    fresh = tmp_path / "not" / "yet"
    assert len(unpack(archive, fresh)) == 5
    assert (fresh / PACKED_FIELDS).read_bytes() == b"fields at the cap"
