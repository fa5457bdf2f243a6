"""The DEM cases of the tiny `test` scene through a real single-node SLURM cluster.

The fixture starts Debian's munged, slurmctld and slurmd (installing slurmctld, slurmd and
munge with apt-get where they are missing; the test is skipped, saying why, only where they
cannot be installed) on this host, with their own key, socket, ports and directories under a
temporary directory, as root (proctrack/linuxproc, task/none, no accounting).  It runs
`snakemake --executor slurm --profile profiles/slurm --config scene=test` for every DEM case
of the scene (fields.nc of the base, mixture and tracer cases, tracers.nc) and checks that
the jobs went through SLURM and wrote the same files as the local run of the scene
(conftest.test_scene_workdir): the same variables with the same values, since a case on one
rank is deterministic.  The fixture stops every daemon it started.

What the SLURM executor needs on a cluster without accounting: `sacct` answers "Slurm
accounting storage is disabled", so the default status command never sees a job finish.
With --slurm-status-command squeue the jobs are followed with `squeue --states=all`, which
lists finished jobs for MinJobAge seconds (600 here; the plugin falls back to sacct when
MinJobAge is below three times --slurm-init-seconds-before-status-checks).
--slurm-no-account skips guessing an account (sacctmgr).  The jobstep executor clears
SLURM_* variables, SLURM_CONF included, before its `srun`, so the `srun` on the PATH of the
jobs is a two-line wrapper that points at this cluster's slurm.conf (a real cluster has its
slurm.conf in the default place or runs configless).
"""

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE

pytestmark = pytest.mark.slow
PACKAGES = ("slurmctld", "slurmd", "munge")
DAEMONS = ("/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd")
CLIENTS = ("sbatch", "squeue", "srun", "scontrol", "sinfo", "scancel")
#: wall-clock bound of the SLURM run of the scene's DEM cases (seconds)
RUN_TIMEOUT = 300
#: per-run wall-clock variables: the only ones allowed to differ from the local run
WALL_CLOCK = {"block_wall_seconds"}
#: attributes that differ between any two runs: wall-clock times and the time stamp
RUN_ATTRIBUTES = {"wall_seconds", "wall_seconds_partner", "history"}


def _missing():
    return [p for p in DAEMONS if not os.access(p, os.X_OK)] + [
        c for c in CLIENTS if shutil.which(c) is None]


def ensure_slurm_installed():
    """Install Debian's slurmctld, slurmd and munge if missing; skip if that is impossible."""
    if not _missing():
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip(f"SLURM is not installed ({', '.join(_missing())} missing) and cannot be "
                    "installed here (needs root and apt-get)")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    log = []
    for command in (["apt-get", "install", "-y", "-qq", *PACKAGES], ["apt-get", "update", "-qq"],
                    ["apt-get", "install", "-y", "-qq", *PACKAGES]):
        try:
            done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
            log.append(f"`{' '.join(command)}` exit {done.returncode}: {done.stderr[-300:]}")
        except subprocess.TimeoutExpired:
            log.append(f"`{' '.join(command)}` timed out")
        if not _missing():
            return
    pytest.skip("SLURM (Debian's slurmctld, slurmd, munge) could not be installed: "
                + " | ".join(log))


def free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Cluster:
    """munged + slurmctld + slurmd of one node, all files under ``root``."""

    def __init__(self, root: Path):
        self.root = root
        self.node = socket.gethostname().split(".")[0]
        self.processes: dict[str, subprocess.Popen] = {}
        for sub in ("munge", "state", "spool", "log", "bin"):
            (root / sub).mkdir(parents=True, exist_ok=True)
        (root / "munge").chmod(0o755)
        self.conf = root / "slurm.conf"
        self.env = {**os.environ, "SLURM_CONF": str(self.conf),
                    "PATH": f"{root / 'bin'}:{os.environ.get('PATH', '')}"}
        # the jobstep executor drops SLURM_CONF before its srun: this srun brings it back
        wrapper = root / "bin" / "srun"
        wrapper.write_text(f"#!/bin/sh\nSLURM_CONF={self.conf} exec {shutil.which('srun')} \"$@\"\n")
        wrapper.chmod(0o755)

    def write_config(self):
        key = self.root / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        memory_mb = int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20 * 0.8)
        cpus = os.cpu_count() or 1
        self.conf.write_text(f"""\
ClusterName=pytest
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.root / 'munge' / 'munge.socket'}
SlurmUser=root
SlurmdUser=root
StateSaveLocation={self.root / 'state'}
SlurmdSpoolDir={self.root / 'spool'}
SlurmctldPidFile={self.root / 'slurmctld.pid'}
SlurmdPidFile={self.root / 'slurmd.pid'}
SlurmctldLogFile={self.root / 'log' / 'slurmctld.log'}
SlurmdLogFile={self.root / 'log' / 'slurmd.log'}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
# finished jobs stay visible to squeue (the executor's status command) this long
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=pytest Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
""")

    def _start(self, name, command):
        log = open(self.root / "log" / f"{name}.out", "w")
        self.processes[name] = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                                env=self.env, start_new_session=True)
        log.close()

    def client(self, *command, timeout=30):
        return subprocess.run(list(command), capture_output=True, text=True, env=self.env,
                              timeout=timeout)

    def start(self):
        self.write_config()
        munge = self.root / "munge"
        self._start("munged", ["/usr/sbin/munged", "--foreground", "--force",
                               f"--socket={munge / 'munge.socket'}",
                               f"--key-file={munge / 'munge.key'}",
                               f"--pid-file={munge / 'munged.pid'}",
                               f"--log-file={munge / 'munged.log'}",
                               f"--seed-file={munge / 'munged.seed'}"])
        self._wait(lambda: (munge / "munge.socket").exists(), 20, "munged")
        self._start("slurmctld", ["/usr/sbin/slurmctld", "-D", "-f", str(self.conf)])
        self._wait(lambda: self.client("scontrol", "ping").returncode == 0
                   and "UP" in self.client("scontrol", "ping").stdout, 60, "slurmctld")
        self._start("slurmd", ["/usr/sbin/slurmd", "-D", "-f", str(self.conf), "-N", self.node])
        self._wait(lambda: self.client("sinfo", "-h", "-o", "%T").stdout.strip() == "idle", 90,
                   "slurmd (node idle)")

    def _wait(self, ready, seconds, what):
        deadline = time.time() + seconds
        while time.time() < deadline:
            for name, process in self.processes.items():
                if process.poll() is not None:
                    raise RuntimeError(f"{name} exited with {process.returncode}:\n"
                                       + self.logs())
            try:
                if ready():
                    return
            except subprocess.TimeoutExpired:
                pass
            time.sleep(0.5)
        raise RuntimeError(f"{what} not ready after {seconds} s:\n" + self.logs())

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-2000:]}"
                         for p in sorted((self.root / "log").glob("*")) if p.is_file())

    def stop(self):
        """Cancel every job, wait for the node to drain, stop slurmd, slurmctld, munged."""
        if self.processes.get("slurmctld") and self.processes["slurmctld"].poll() is None:
            try:
                self.client("scancel", "--full", "--user", "root", timeout=10)
                deadline = time.time() + 30
                while time.time() < deadline and self.client(
                        "squeue", "-h", "-t", "PENDING,RUNNING,COMPLETING", timeout=10).stdout.strip():
                    time.sleep(0.5)
            except subprocess.TimeoutExpired:
                pass
        for name in ("slurmd", "slurmctld", "munged"):
            process = self.processes.get(name)
            if process is None or process.poll() is not None:
                continue
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)


@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    ensure_slurm_installed()
    cluster = Cluster(tmp_path_factory.mktemp("slurm"))
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
    assert all(p.poll() is not None for p in cluster.processes.values())


def dem_targets(config: dict) -> list[str]:
    from analysis.campaign.config import get_scene, scene_cases

    _, scene = get_scene({**config, "scene": "test"})
    cases = scene_cases(scene)
    targets = [f"results/test/{study}/{case.name}/fields.nc" for study, specs in cases.items()
               for case in specs]
    return targets + [f"results/test/tracer/{case.name}/tracers.nc" for case in cases["tracer"]]


def run_through_slurm(cluster, workdir, targets, timeout):
    """snakemake --executor slurm (the repo's profile) for ``targets`` in ``workdir``."""
    command = SNAKEMAKE + [
        "-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
        "--profile", str(PROJECT / "profiles" / "slurm"),
        "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "1",
        "--slurm-no-account", "--slurm-keep-successful-logs", *targets,
        "--config", "scene=test"]
    before = {line.split("|")[0] for line in cluster.client(
        "squeue", "-h", "-t", "all", "-o", "%i").stdout.split()}
    start = time.time()
    try:
        result = subprocess.run(command, capture_output=True, text=True, cwd=workdir,
                                env=cluster.env, timeout=timeout)
    except subprocess.TimeoutExpired as error:
        pytest.fail(f"the SLURM run took more than {timeout} s:\n"
                    f"{(error.stderr or b'')[-4000:]}\n{cluster.logs()}")
    seconds = time.time() - start
    jobs = cluster.client("squeue", "-h", "-t", "all", "-o", "%i|%T|%j|%k|%C").stdout
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-6000:] + cluster.logs()
    return {"workdir": workdir, "targets": targets, "output": output, "seconds": seconds,
            "jobs": [line.split("|") for line in jobs.splitlines()
                     if line.strip() and line.split("|")[0] not in before]}


@pytest.fixture(scope="module")
def slurm_run(slurm_cluster, tmp_path_factory):
    workdir = tmp_path_factory.mktemp("slurm_campaign")
    shutil.copy(PROJECT / "config.yaml", workdir / "config.yaml")
    targets = dem_targets(yaml.safe_load((PROJECT / "config.yaml").read_text()))
    return run_through_slurm(slurm_cluster, workdir, targets, RUN_TIMEOUT)


@pytest.fixture(scope="module")
def slurm_mpi_run(slurm_cluster, slurm_run, tmp_path_factory):
    """The base case again on 2 MPI ranks (one SLURM job of 2 tasks), same base packing."""
    workdir = tmp_path_factory.mktemp("slurm_mpi")
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scenes"]["test"]["mpi_ranks"] = 2
    (workdir / "config.yaml").write_text(yaml.safe_dump(config))
    shutil.copytree(slurm_run["workdir"] / "resources" / "base", workdir / "resources" / "base")
    target = [t for t in slurm_run["targets"] if t.startswith("results/test/base/")]
    return run_through_slurm(slurm_cluster, workdir, target, 180)


def test_every_dem_job_ran_as_a_slurm_job(slurm_run):
    output, jobs = slurm_run["output"], slurm_run["jobs"]
    submitted = [line for line in output.splitlines() if "has been submitted with SLURM jobid" in line]
    # base packing, the base, mixture and tracer cases: one SLURM job each
    assert len(submitted) == 4, output[-4000:]
    for rule in ("base_packing", "simulate_base", "simulate_mixture", "simulate_tracer"):
        assert any(f"rule_{rule}" in line for line in submitted), rule
    assert len(jobs) == 4 and all(state == "COMPLETED" for _, state, *_ in jobs), jobs
    assert len({name for _, _, name, *_ in jobs}) == 1  # named by this run's id
    assert {comment.split("_wildcards_")[0] for *_, comment, _ in jobs} == {
        "rule_base_packing", "rule_simulate_base", "rule_simulate_mixture", "rule_simulate_tracer"}
    assert slurm_run["seconds"] < RUN_TIMEOUT


def test_slurm_outputs_match_the_local_run(slurm_run, test_scene_workdir):
    for target in slurm_run["targets"]:
        remote, local = slurm_run["workdir"] / target, test_scene_workdir / target
        assert remote.exists(), target
        with xr.open_dataset(remote) as a, xr.open_dataset(local) as b:
            assert set(a.data_vars) == set(b.data_vars), target
            assert set(a.coords) == set(b.coords), target
            for name in set(a.data_vars) - WALL_CLOCK:
                np.testing.assert_array_equal(a[name].values, b[name].values,
                                              err_msg=f"{target}: {name}")
            # wall seconds and the history's time stamp differ between any two runs
            attrs = set(a.attrs) - RUN_ATTRIBUTES
            assert attrs == set(b.attrs) - RUN_ATTRIBUTES, target
            for key in attrs:
                assert str(a.attrs[key]) == str(b.attrs[key]), (target, key)


def test_two_rank_case_runs_as_one_slurm_job_of_two_tasks(slurm_mpi_run, test_scene_workdir):
    (job,) = slurm_mpi_run["jobs"]
    _, state, _, comment, cpus = job
    assert state == "COMPLETED" and comment.startswith("rule_simulate_base")
    assert int(cpus) == 2  # --ntasks=2 --cpus-per-task=1
    assert "mpiexec -n 2" in slurm_mpi_run["output"]
    (target,) = slurm_mpi_run["targets"]
    with xr.open_dataset(slurm_mpi_run["workdir"] / target) as a, \
            xr.open_dataset(test_scene_workdir / target) as b:
        assert a.attrs["mpi_ranks"] == 2 and b.attrs["mpi_ranks"] == 1
        assert set(a.data_vars) == set(b.data_vars)
        assert a.attrs["atoms"] == b.attrs["atoms"]
        assert a.attrs["production_time"] == pytest.approx(b.attrs["production_time"])
