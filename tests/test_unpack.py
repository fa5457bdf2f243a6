"""``python -m analysis.campaign unpack`` into a fresh clone (issue 20, point 3): the packed
outputs must count as newer than the clone's scripts, or Snakemake reruns finished DEM jobs
(seen on a fresh machine: the base packing, packed hours before the clone, was scheduled again
for "code has changed", i.e. its output older than ``make_base.py``)."""

import io
import os
import subprocess
import sys
import tarfile
import time

PACKED = {  # member → its modification time in the pack (hours before the clone)
    "resources/base/base.npz": 1_000_000_000.0,
    "results/scene/checkpoints/mixture/case/state.json": 1_000_003_600.0,
    ".snakemake/metadata/cmVzb3VyY2Vz": 1_000_000_010.0,
}


def write_pack(path):
    with tarfile.open(path, "w:gz") as tar:
        for name, mtime in PACKED.items():
            data = name.encode()
            info = tarfile.TarInfo(name)
            info.size, info.mtime = len(data), mtime
            tar.addfile(info, io.BytesIO(data))


def run_unpack(archive, workdir):
    return subprocess.run([sys.executable, "-m", "analysis.campaign", "unpack", str(archive),
                           "--workdir", str(workdir)], capture_output=True, text=True, cwd=workdir)


def test_unpacked_outputs_are_newer_than_the_clone_and_keep_their_order(tmp_path):
    """Every member ends newer than a script written before the unpack, in the pack's order."""
    archive, clone = tmp_path / "campaign.tar.gz", tmp_path / "clone"
    write_pack(archive)
    (clone / "workflow" / "scripts").mkdir(parents=True)
    script = clone / "workflow" / "scripts" / "make_base.py"
    script.write_text("# checked out just now\n")
    before = time.time()
    result = run_unpack(archive, clone)  # the command needs no config.yaml and no scene
    assert result.returncode == 0, result.stderr
    assert "3 files unpacked" in result.stdout
    stamps = {name: os.stat(clone / name).st_mtime for name in PACKED}
    assert all(stamp >= script.stat().st_mtime for stamp in stamps.values())
    assert min(stamps.values()) >= before - 1.0 and max(stamps.values()) < before + 60.0
    by_pack = sorted(PACKED, key=PACKED.get)
    assert sorted(stamps, key=stamps.get) == by_pack
    assert len(set(stamps.values())) == len(PACKED)  # no two distinct times made equal
    for name in PACKED:
        assert (clone / name).read_text() == name


def test_the_command_refuses_to_overwrite_a_campaign(tmp_path):
    archive = tmp_path / "campaign.tar.gz"
    write_pack(archive)
    (tmp_path / "resources" / "base").mkdir(parents=True)
    (tmp_path / "resources" / "base" / "base.npz").write_text("a finished base")
    result = run_unpack(archive, tmp_path)
    assert result.returncode == 2
    assert "exists" in result.stderr and "fresh checkout" in result.stderr
    assert (tmp_path / "resources" / "base" / "base.npz").read_text() == "a finished base"
