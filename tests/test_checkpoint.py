"""Checkpoints as data (JSON + npz + LAMMPS restart, checked on load) and the stop on a
signal, in-process on a tiny mixture case (~3 s of LAMMPS per run):

* a stop on a signal part-way through a production block commits the checkpoint staged at
  the block's start; the state saved there round-trips exactly (every array, the RNG, the
  MSD accumulator's pending origins) and two resumes from copies of it give bit-identical
  fields, with the steps and samples of an uninterrupted run;
* a truncated or overwritten state.json, npz or restart file is discarded with a warning
  naming it, and the case starts over and gives the uninterrupted run's fields bit for bit;
* a damaged base-packing file stops the case with a message naming it and what to do.
"""

import copy
import logging
import shutil
import signal
from collections import deque

import numpy as np
import pytest

from analysis.dem import signals
from analysis.dem.base import BaseCacheError, generate_base, load_base, save_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.checkpoint import Checkpointer, case_fingerprint
from analysis.dem.chute import ChuteSimulation

#: production block during which the test's signal arrives (its start is the rollback point)
STOPPED_BLOCK = 1


def tiny_case():
    protocol = Protocol(spinup_time=1.0, segment_time=1.0, steady_window=4,
                        min_equilibration_time=4.0, max_equilibration_time=4.0,
                        production_time=4.0, n_blocks=4, sample_interval=0.1, msd_max_lag=1.0,
                        msd_fit_start=0.3, msd_origin_interval=0.5)
    return ChuteCase(name="tiny", study="mixture", theta_deg=25.0, height=5.0, length_x=6.0,
                     length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5, protocol=protocol,
                     seed=3, initial_arrangement="mixed")


def run(base, checkpoint_dir):
    """Fields of the tiny case run to the end with checkpoints in ``checkpoint_dir``."""
    sim = ChuteSimulation(tiny_case(), base_positions=base, checkpoint_dir=checkpoint_dir,
                          checkpoint_seconds=1e9)
    try:
        production, equilibration = sim.execute()
        ds = sim.fields_dataset(production, equilibration)
        return ds.drop_vars("block_wall_seconds"), sim.state["resumes"]
    finally:
        sim.close()


def same_fields(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    assert a.attrs["steps"] == b.attrs["steps"]


def deep_equal(a, b, where="state"):
    assert type(a) is type(b), f"{where}: {type(a)} != {type(b)}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            deep_equal(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple, deque)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            deep_equal(x, y, f"{where}[{i}]")
    elif hasattr(a, "__dict__"):
        deep_equal(vars(a), vars(b), f"{where}.{type(a).__name__}")
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def base():
    return generate_base(6.0, 6.0, seed=5, settle_time=15.0)["positions"]


@pytest.fixture(scope="module")
def straight(base, tmp_path_factory):
    return run(base, tmp_path_factory.mktemp("straight") / "checkpoints")[0]


@pytest.fixture(scope="module")
def stopped(base, tmp_path_factory):
    """A run stopped by a (simulated) SIGTERM early in production block STOPPED_BLOCK; the
    driver's state at each safe point is kept for comparison."""
    directory = tmp_path_factory.mktemp("stopped") / "checkpoints"
    sim = ChuteSimulation(tiny_case(), base_positions=base, checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    at_safe_points = []
    safe_point, read_block = sim._safe_point, sim._read_block

    def keep_state():
        safe_point()
        at_safe_points.append(copy.deepcopy(sim.state))

    def signal_after_block(block, *args):
        read_block(block, *args)
        if block == STOPPED_BLOCK - 1:
            signals._note(signal.SIGTERM, None)  # what the installed handler does

    sim._safe_point, sim._read_block = keep_state, signal_after_block
    try:
        with pytest.raises(signals.StoppedBySignal) as stop:
            sim.execute()
    finally:
        signals._received.clear()
        sim.close()
    return {"directory": directory, "stop": stop.value, "state": at_safe_points[-1],
            "steps_at_stop": sim.steps_done}


@pytest.mark.slow
def test_signal_commits_the_checkpoint_of_the_block_start(stopped):
    stop = stopped["stop"]
    assert stop.exit_status == 128 + signal.SIGTERM
    assert "checkpointed on the signal" in str(stop) and "run the same command" in str(stop)
    assert str(stopped["directory"]) in str(stop)
    saved = Checkpointer(stopped["directory"], case_fingerprint(tiny_case())).load()
    assert saved["phase"] == "production"
    assert saved["production"]["block"] == STOPPED_BLOCK  # rolled back to the block's start
    assert saved["steps_done"] < stopped["steps_at_stop"]
    # one generation on disk, nothing staged or temporary left beside it
    names = sorted(p.name for p in stopped["directory"].iterdir())
    g = saved["generation"]
    assert names == [f"state-{g}.npz", f"state-{g}.restart", "state.json"]


@pytest.mark.slow
def test_saved_state_round_trips_exactly(stopped):
    saved = Checkpointer(stopped["directory"], case_fingerprint(tiny_case())).load()
    saved.pop("generation")
    expected = {k: v for k, v in stopped["state"].items() if k != "generation"}
    deep_equal(saved, expected)
    origins = saved["production"]["msd"]._origins
    assert isinstance(origins, deque) and len(origins) > 0  # pending MSD origins kept


@pytest.mark.slow
def test_resumes_from_the_same_checkpoint_agree_bit_for_bit(stopped, straight, base, tmp_path):
    copies = [tmp_path / name for name in ("a", "b")]
    results = []
    for directory in copies:
        shutil.copytree(stopped["directory"], directory)
        results.append(run(base, directory))
    (a, resumes_a), (b, resumes_b) = results
    assert resumes_a == resumes_b == 1
    same_fields(a, b)
    assert a.attrs["steps"] == straight.attrs["steps"]
    np.testing.assert_array_equal(a["block_samples"].values, straight["block_samples"].values)


def damage(path, how):
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:  # overwritten with garbage of the same length (a crash mid-write, a bad disk)
        path.write_bytes(np.random.default_rng(0).bytes(len(data)))


@pytest.mark.parametrize("how", ["truncated", "overwritten"])
@pytest.mark.parametrize("which", ["state.json", "npz", "restart"])
@pytest.mark.slow
def test_damaged_checkpoint_is_discarded_and_the_case_starts_over(
        stopped, straight, base, tmp_path, caplog, which, how):
    directory = tmp_path / "checkpoints"
    shutil.copytree(stopped["directory"], directory)
    target = directory / "state.json" if which == "state.json" else next(
        directory.glob(f"state-*.{which}"))
    damage(target, how)
    with caplog.at_level(logging.WARNING, logger="analysis.dem.checkpoint"):
        ds, resumes = run(base, directory)
    assert resumes == 0
    warning = " ".join(r.getMessage() for r in caplog.records)
    assert str(target) in warning and "discarded" in warning and "starts over" in warning
    same_fields(ds, straight)  # a clean restart: the uninterrupted run's fields exactly


@pytest.mark.parametrize("how", ["truncated", "overwritten"])
@pytest.mark.slow
def test_damaged_base_packing_names_the_file_and_the_fix(tmp_path, how):
    path = tmp_path / "base_Lx6_Lz6_t1.2_seed1.npz"
    save_base(generate_base(4.0, 4.0, seed=1, settle_time=2.0), path)
    assert load_base(path)["positions"].shape[1] == 3
    damage(path, how)
    with pytest.raises(BaseCacheError) as error:
        load_base(path)
    message = str(error.value)
    assert str(path) in message and "Delete it" in message and "rebuilds it" in message


#: (phase, health check after which the signal arrives, how many such checks first)
EARLIER_STOPS = {"spinup": ("during the spin-up", 3), "equilibration": ("during equilibration", 2)}


@pytest.mark.parametrize("phase", sorted(EARLIER_STOPS))
@pytest.mark.slow
def test_signal_in_spinup_or_equilibration_resumes_to_the_same_steps(
        phase, base, straight, tmp_path):
    """The spin-up is saved at the chunk where the signal was seen; an equilibration
    segment is rolled back to its start; either way the resumed case runs the steps and
    segments of the uninterrupted one."""
    where, after = EARLIER_STOPS[phase]
    directory = tmp_path / "checkpoints"
    sim = ChuteSimulation(tiny_case(), base_positions=base, checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    seen, check_health = [], sim.check_health

    def signal_after(where_now, *args, **kwargs):
        check_health(where_now, *args, **kwargs)
        seen.append(where_now)
        if seen.count(where) == after:
            signals._note(signal.SIGTERM, None)

    sim.check_health = signal_after
    try:
        with pytest.raises(signals.StoppedBySignal):
            sim.execute()
        steps_at_stop = sim.steps_done
    finally:
        signals._received.clear()
        sim.close()
    saved = Checkpointer(directory, case_fingerprint(tiny_case())).load()
    assert saved["phase"] == phase
    if phase == "spinup":  # saved where it stopped: one chunk after the 3rd health check
        assert saved["steps_done"] == steps_at_stop
    else:  # rolled back to the start of the segment the signal interrupted
        assert len(saved["equilibration"]["energies"]) == after
        assert saved["steps_done"] < steps_at_stop
    ds, resumes = run(base, directory)
    assert resumes == 1
    assert ds.attrs["steps"] == straight.attrs["steps"]
    assert ds.sizes["segment"] == straight.sizes["segment"]
    np.testing.assert_array_equal(ds["block_samples"].values, straight["block_samples"].values)


def test_an_old_pickle_checkpoint_is_never_loaded(tmp_path, caplog):
    directory = tmp_path / "checkpoints"
    directory.mkdir()
    marker = tmp_path / "pwned"
    # a pickle that runs `touch <marker>` when loaded
    (directory / "state.pkl").write_bytes(f"cos\nsystem\n(S'touch {marker}'\ntR.".encode())
    (directory / "state-1.restart").write_bytes(b"restart")
    with caplog.at_level(logging.WARNING, logger="analysis.dem.checkpoint"):
        assert Checkpointer(directory, case_fingerprint(tiny_case())).load() is None
    assert "state.pkl" in caplog.text and "never loaded" in caplog.text
    assert not directory.exists() and not marker.exists()
