"""The production phase of a chute-flow case (§2, step 4) and its stop rule.

``n_blocks`` blocks (up to ``max_blocks`` with a convergence-aware stop): LAMMPS' fix
ave/chunk gives each block's means of the number densities, velocities and stresses per
bin (:file:`chute_averaging.lmp`); Python samples the per-atom arrays every
``sample_interval`` for the y mean square displacement by starting bin, the granular
temperature and the normal/tangential split of the contact forces.  A tracer case runs the
tracer protocol (:mod:`.tracers`) in each block.

The production state (``state["production"]``: the block counter, the accumulators and the
block means so far) is what a checkpoint stores between blocks; :func:`new_state` makes it
and :func:`results` turns it into what :func:`analysis.dem.output.fields_dataset` takes.

Stop rule (:func:`production_error`): after ``n_blocks`` blocks, stop once the relative
standard error of the bulk velocity (and, for a mixture, the RMS standard error of the bulk
f) is at most ``target_error``; never before ``n_blocks`` nor after ``max_blocks``.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from analysis.core.contact import PARTICLE_VOLUME
from analysis.dem import extract, tracers
from analysis.dem.fragments import render
from analysis.dem.progress import ProgressReporter
from analysis.fields.bulk_region import RUN_CONTROL_EXCLUSION, bulk_bins
from analysis.fields.msd import MSDByStartingBin
from analysis.fields.profiles import ContactForceAccumulator, FluctuationAccumulator

LOG = logging.getLogger(__name__)
#: columns of the production fix ave/chunk arrays (chute_averaging.lmp: coordinate, count,
#: then the values in order)
BLOCK_COLUMNS = {"avg_all": 6, "avg_heavy": 4, "avg_light": 4, "avg_stress": 6}
#: the block means kept per bin (besides the stresses)
BLOCK_FIELDS = ("number_density", "number_density_heavy", "number_density_light",
                "velocity_x", "velocity_x_heavy", "velocity_x_light")


def new_state(types: np.ndarray, edges: np.ndarray, plan: dict, tracer_case: bool) -> dict:
    """The production state before the first block (``types``: every atom's LAMMPS type)."""
    n_blocks, n_bins = plan["max_blocks"], len(edges) - 1
    flow_mask = types != 3
    species = (types[flow_mask] == 2).astype(int)
    prod = {
        "block": 0, "flow_mask": flow_mask, "species": species,
        "msd": MSDByStartingBin(edges, plan["max_lag"], plan["origin_every"], n_blocks,
                                groups=np.zeros_like(species) if tracer_case else species,
                                n_groups=2),
        "fluct": FluctuationAccumulator(edges, n_blocks),
        "forces": ContactForceAccumulator(edges, n_blocks),
        "block_data": {k: np.zeros((n_blocks, n_bins)) for k in BLOCK_FIELDS},
        "tracer_records": [], "block_wall": np.zeros(n_blocks),
        "block_samples": np.zeros(n_blocks, dtype=int), "wall_so_far": 0.0,
    }
    prod["block_data"]["stress_sum"] = np.zeros((n_blocks, 4, n_bins))
    return prod


def production_error(block_data: dict, n_done: int, edges: np.ndarray, mixture: bool) -> float:
    """Error measure of the stop rule over the bulk bins
    (:func:`analysis.fields.bulk_region.bulk_bins`, run-control exclusion): the relative
    standard error of the bulk mean velocity over the blocks, or for a mixture the larger of
    that and the RMS standard error of the bulk f."""
    density = block_data["number_density"][:n_done]
    phi = density.mean(axis=0) * PARTICLE_VOLUME
    bulk = np.flatnonzero(bulk_bins(0.5 * (edges[:-1] + edges[1:]), phi, RUN_CONTROL_EXCLUSION))
    if bulk.size < 1:
        return float("inf")
    velocity = block_data["velocity_x"][:n_done][:, bulk].mean(axis=1)
    error = np.std(velocity, ddof=1) / np.sqrt(n_done) / max(abs(velocity.mean()), 1e-12)
    if mixture:
        with np.errstate(invalid="ignore", divide="ignore"):
            f = block_data["number_density_heavy"][:n_done][:, bulk] / density[:, bulk]
        f_error = np.sqrt(np.nanmean(np.nanvar(f, axis=0, ddof=1) / n_done))
        error = max(error, float(f_error))
    return float(error)


def read_block(lmp, block: int, block_data: dict, n_bins: int) -> None:
    """Store the block means of the fix ave/chunk arrays of the block just finished."""
    arrays = {fid: extract.chunk_array(lmp, fid, n_bins, nc) for fid, nc in BLOCK_COLUMNS.items()}
    # columns: 0 coord, 1 count, then the values in order
    block_data["number_density"][block] = arrays["avg_all"][:, 2]
    block_data["velocity_x"][block] = arrays["avg_all"][:, 3]
    block_data["number_density_heavy"][block] = arrays["avg_heavy"][:, 2]
    block_data["velocity_x_heavy"][block] = arrays["avg_heavy"][:, 3]
    block_data["number_density_light"][block] = arrays["avg_light"][:, 2]
    block_data["velocity_x_light"][block] = arrays["avg_light"][:, 3]
    block_data["stress_sum"][block] = arrays["avg_stress"][:, 2:6].T


def results(prod: dict, plan: dict, edges: np.ndarray, timestep: float) -> dict:
    """What the fields file is made of, from the production state after the last block."""
    done = prod["block"]
    msd, fluct, forces = prod["msd"], prod["fluct"], prod["forces"]
    block_data = {k: v[:done] for k, v in prod["block_data"].items()}
    fluct.moments = fluct.moments[:done]
    forces.sums, forces.counts = forces.sums[:done], forces.counts[:done]
    msd.sum_sq, msd.count = msd.sum_sq[:done], msd.count[:done]
    fluct_sq, _ = fluct.mean_square_fluctuation()
    normal, tangential = forces.block_means()
    block_data["fluctuation_sq"] = fluct_sq
    block_data["msd"] = msd.msd()
    block_data["contact_force_y_normal"] = normal
    block_data["contact_force_y_tangential"] = tangential
    sample_steps, block_steps = plan["sample_steps"], plan["block_steps"]
    lag_times = np.arange(plan["max_lag"] + 1) * sample_steps * timestep
    return {"blocks": block_data, "edges": edges, "lag_times": lag_times,
            "block_duration": block_steps * timestep, "n_blocks": done,
            "production_steps": done * block_steps, "tracers": prod["tracer_records"],
            "sample_interval": sample_steps * timestep,
            "block_wall_seconds": prod["block_wall"][:done],
            "block_samples": prod["block_samples"][:done],
            "samples_per_block": plan["samples_per_block"],
            "stopped_by": prod.get("stopped_by", "n_blocks"),
            "production_error": prod.get("last_error", float("nan")),
            "ordering": list(prod.get("ordering", []))}


class ProductionPhase:
    """The production phase of :class:`analysis.dem.chute.ChuteSimulation` (a mixin: it uses
    the simulation's LAMMPS instance, case, state and health checks)."""

    def produce(self) -> dict:
        """Production window: block means from LAMMPS, per-atom samples in Python."""
        edges, plan = self.bin_edges(), self.production_plan()
        prod = self.state.get("production")
        if prod is None:
            self.lmp.command("reset_timestep 0")
            prod = new_state(extract.gather(self.lmp, "type", integer=True), edges, plan,
                             self.case.tracer is not None)
            self.state["production"] = prod
        self._define_block_averaging(edges, plan)
        reporter = ProgressReporter(f"{self.case.name} production",
                                    plan["max_blocks"] * plan["block_steps"], self.timestep,
                                    self.progress_seconds)
        reporter.advance(prod["block"] * plan["block_steps"])
        LOG.info("%s: production %s at block %d: %d to %d blocks of %.3g (d/g)^0.5 (%d steps "
                 "each)", self.case.name, "starts" if prod["block"] == 0 else "resumes",
                 prod["block"], plan["n_blocks"], plan["max_blocks"],
                 plan["block_steps"] * self.timestep, plan["block_steps"])
        attempt_start = time.perf_counter()
        for block in range(prod["block"], plan["max_blocks"]):
            self._safe_point()
            self._run_block(prod, block, plan, reporter)
            self._read_block(block, prod["block_data"], len(edges) - 1)
            self.check_inventory(f"after production block {block}")
            self._record_ordering(prod.setdefault("ordering", []))
            prod["block_wall"][block] = prod["wall_so_far"] + time.perf_counter() - attempt_start
            prod["block"] = block + 1
            if self._production_done(prod, plan, edges):
                break
            if block < plan["max_blocks"] - 1:
                prod["wall_so_far"] = prod["block_wall"][block]
                attempt_start = time.perf_counter()
        # close the MSD origins that started in the last block (their lags run past it)
        for _ in range(plan["max_lag"]):
            self.run(plan["sample_steps"], pre=False)
            x = extract.gather(self.lmp, "x", count=3)
            prod["msd"].add_sample(x[prod["flow_mask"], 1], block=None)
        return results(prod, plan, edges, self.timestep)

    def _define_block_averaging(self, edges: np.ndarray, plan: dict) -> None:
        profile_bins = max(1, int(round((self.layer.y_high - float(self.lmp.extract_box()[0][1]))
                                        / self.case.bin_width)))
        self.lmp.commands_string(render(
            "chute_averaging", bin_width=self.case.bin_width, y_bins_top=float(edges[-1]),
            profile_bins=profile_bins, every=plan["every"],
            repeat=plan["block_steps"] // plan["every"], block_steps=plan["block_steps"]))
        self.run(0)

    def _run_block(self, prod: dict, block: int, plan: dict, reporter) -> None:
        """One block: its samples, or the tracer protocol of a tracer case."""
        sample_steps = plan["sample_steps"]

        if self.case.tracer is None:
            for _ in range(plan["samples_per_block"]):
                self.run(sample_steps, pre=False)
                reporter.advance(sample_steps)
                self._sample(prod, block)
                prod["block_samples"][block] += 1
            return

        def sample(block=block):
            prod["block_samples"][block] += 1
            return self._sample(prod, block)

        prod["tracer_records"].append(tracers.tracer_block(
            self, block, sample_steps, plan["samples_per_block"], sample, reporter.advance))

    def _production_done(self, prod: dict, plan: dict, edges: np.ndarray) -> bool:
        """The stop rule after a block (records why the production stopped)."""
        done, n_blocks, min_blocks = prod["block"], plan["max_blocks"], plan["n_blocks"]
        if done < min_blocks:
            return False
        if done == n_blocks:
            prod["stopped_by"] = "max_blocks" if n_blocks > min_blocks else "n_blocks"
            return True
        error = production_error(prod["block_data"], done, edges, self.mixture)
        prod["last_error"] = error
        target = self.case.protocol.target_error
        if target is None:
            prod["stopped_by"] = "n_blocks"
            return True
        if error <= target:
            prod["stopped_by"] = "target_error"
            LOG.info("%s: target error %.3g reached after %d blocks (error %.3g)",
                     self.case.name, target, done, error)
            return True
        return False

    def _read_block(self, block: int, block_data: dict, n_bins: int) -> None:
        read_block(self.lmp, block, block_data, n_bins)

    def _sample(self, prod: dict, block: int, positions=None):
        x = extract.gather(self.lmp, "x", count=3) if positions is None else positions
        v = extract.gather(self.lmp, "v", count=3)
        flow_mask, species = prod["flow_mask"], prod["species"]
        y = x[flow_mask, 1]
        prod["msd"].add_sample(y, block)
        prod["fluct"].add_sample(y, v[flow_mask], species, block)
        normal, tangential = self.contact_force_split()
        prod["forces"].add_sample(y, normal[flow_mask], tangential[flow_mask], block)
        self.check_health("during production", positions=x, overlap_known=True)
        return x
