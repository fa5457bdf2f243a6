"""Numerical stability of the contact model against stiffness and time step (§2: k_n, dt).

For every normal stiffness k_n and time-step fraction dt/t_c of the lightest pair:

* **two-sphere collisions** (:func:`.collisions.head_on_collision`) of light–light and
  light–heavy pairs: normal restitution e_n (target 0.88), contact time against the
  analytic t_c = sqrt(m_eff/k_n) sqrt(π² + ln² e_n), peak overlap against the analytic one;
* **elastic frictionless gas** (e_n = 1, μp = 0) in a periodic cube: relative drift of the
  total energy E = Σ ½mv² + Σ ½k_n δ² over a given number of collisions per particle;
  collisions are counted as (time-averaged number of contacts) × time / t_c;
* **short chute run**: the largest overlap seen while a lattice-started layer spins up at
  30° (the most violent phase of every case).

A setting is *stable* when |e_n − e_target| ≤ 0.01, |t_contact/t_c − 1| ≤ 0.05,
|ΔE/E| ≤ 1e-3 and the chute overlap ≤ 0.02 d (criteria in :data:`CRITERIA`).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core.contact import (
    PARTICLE_VOLUME,
    ContactModel,
    collision_time,
    maximum_overlap,
    reduced_mass,
)
from analysis.core.variables import describe
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import ChuteSimulation
from analysis.dem.collisions import head_on_collision
from analysis.dem.extract import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR
from analysis.dem.fragments import render
from analysis.dem.lammps_loader import new_lammps

CRITERIA = {
    "restitution_error": 0.01,
    "contact_time_error": 0.05,
    "energy_drift": 1.0e-3,
    "chute_overlap": 0.02,
}


def collision_errors(model: ContactModel, mass_ratios, impact_speed: float = 1.0) -> list[dict]:
    """Two-sphere collisions at the model's dt (fraction of the light pair's t_c)."""
    dt = model.timestep((1.0,))
    rows = []
    for mass in [1.0, *mass_ratios]:
        result = head_on_collision(model, 1.0, mass, impact_speed=impact_speed, timestep=dt)
        m_eff = reduced_mass(1.0, mass)
        t_c = collision_time(model.normal_stiffness, model.restitution, m_eff)
        peak = maximum_overlap(model.normal_stiffness, model.restitution, m_eff, impact_speed)
        rows.append({
            "pair": f"1:{mass:g}",
            "restitution": result["restitution"],
            "restitution_error": result["restitution"] - model.restitution,
            "contact_time_ratio": result["contact_time"] / t_c,
            "max_overlap": result["max_overlap"],
            "max_overlap_ratio": result["max_overlap"] / peak,
        })
    return rows


#: the elastic gas of :func:`elastic_gas_drift` unless the scene's ``stability.gas`` says
GAS_DEFAULTS = dict(n_atoms=100, packing_fraction=0.3, speed=10.0, collisions_per_particle=1000.0,
                    seed=1)
#: the chute spin-up of :func:`chute_overlap` (height d, duration (d/g)^½) unless configured
CHUTE_DEFAULTS = dict(height=6.0, duration=2.0)
#: longest simulated time of one gas run, (d/g)^½, whatever its collision count
GAS_MAX_TIME = 1.0e4


def enskog_collision_frequency(packing_fraction: float, speed: float) -> float:
    """Collisions per particle per unit time of a hard-sphere gas of diameter 1 (Enskog):
    ν = 4 n g0 √(π T/m), n = φ/V_p, T/m = speed²/3 (rms speed), g0 = (1 − φ/2)/(1 − φ)³."""
    g0 = (1.0 - 0.5 * packing_fraction) / (1.0 - packing_fraction) ** 3
    return 4.0 * packing_fraction / PARTICLE_VOLUME * g0 * math.sqrt(math.pi * speed**2 / 3.0)


def study_work(normal_stiffness, timestep_fractions, box_length: float, n_base: int,
               gas: dict | None = None, chute: dict | None = None) -> list[tuple[int, int]]:
    """(atoms, steps) of the LAMMPS runs of :func:`stability_study`, before it runs: the gas
    runs from the Enskog collision frequency, the chute spin-ups from their duration (the
    two-sphere collisions are negligible)."""
    gas, chute = {**GAS_DEFAULTS, **(gas or {})}, {**CHUTE_DEFAULTS, **(chute or {})}
    work = []
    gas_time = min(GAS_MAX_TIME, gas["collisions_per_particle"]
                   / enskog_collision_frequency(gas["packing_fraction"], gas["speed"]))
    n_flow = int(round(Protocol().nominal_packing_fraction * box_length**2 * chute["height"]
                       / PARTICLE_VOLUME))
    for kn in normal_stiffness:
        for fraction in timestep_fractions:
            work.append((int(gas["n_atoms"]), int(math.ceil(
                gas_time / (fraction * collision_time(kn, 1.0, 0.5))))))
            model = ContactModel(normal_stiffness=kn, timestep_fraction=fraction)
            work.append((n_base + n_flow, int(round(chute["duration"] / model.timestep((1.0,))))))
    return work


def elastic_gas_drift(normal_stiffness: float, timestep_fraction: float, **gas) -> dict:
    """Relative energy drift of an elastic frictionless gas after the given collisions
    (settings: :data:`GAS_DEFAULTS`)."""
    gas = {**GAS_DEFAULTS, **gas}
    n_atoms, packing_fraction, speed = gas["n_atoms"], gas["packing_fraction"], gas["speed"]
    collisions_per_particle, seed = gas["collisions_per_particle"], gas["seed"]
    t_c = collision_time(normal_stiffness, 1.0, 0.5)
    dt = timestep_fraction * t_c
    length = (n_atoms * PARTICLE_VOLUME / packing_fraction) ** (1.0 / 3.0)
    lmp = new_lammps()
    try:
        lmp.commands_string(render("elastic_gas", length=length, n_atoms=n_atoms, seed=seed,
                                   kn=normal_stiffness, kt=2.0 / 7.0 * normal_stiffness,
                                   temperature=speed**2 / 3.0, timestep=dt))
        lmp.command("compute pairs all pair/local dist cutoff radius")
        lmp.command("run 0")

        def energy():
            kinetic = lmp.extract_compute("ke", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
            dist = lmp.numpy.extract_compute("pairs", 2, 1)
            overlap = 0.0 if dist is None else np.clip(1.0 - np.asarray(dist), 0, None)
            return kinetic + 0.5 * normal_stiffness * float(np.sum(overlap**2))

        e0 = energy()
        chunk = max(10, int(round(20 * t_c / dt)))
        contacts_time = 0.0
        collisions = 0.0
        worst = 0.0
        steps = 0
        while collisions < collisions_per_particle:
            n_sample = 0
            contact_sum = 0.0
            for _ in range(10):
                lmp.command(f"run {chunk // 10} pre no post no")
                contact_sum += lmp.extract_compute("n_contacts", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
                n_sample += 1
            steps += 10 * (chunk // 10)
            contacts_time += contact_sum / n_sample / 2.0 * 10 * (chunk // 10) * dt
            collisions = 2.0 * contacts_time / t_c / n_atoms
            worst = max(worst, abs(energy() - e0) / e0)
            if steps * dt > GAS_MAX_TIME:
                break
        drift = (energy() - e0) / e0
    finally:
        lmp.close()
    return {"energy_drift": drift, "max_energy_deviation": worst,
            "collisions_per_particle": collisions, "simulated_time": steps * dt,
            "timestep": dt}


def chute_overlap(normal_stiffness: float, timestep_fraction: float, base_positions,
                  length: float, height: float = CHUTE_DEFAULTS["height"],
                  duration: float = CHUTE_DEFAULTS["duration"]) -> dict:
    """Largest overlap while a lattice-started layer spins up at 30° for ``duration``."""
    model = ContactModel(normal_stiffness=normal_stiffness, timestep_fraction=timestep_fraction)
    case = ChuteCase(name=f"stability_kn{normal_stiffness:g}_dt{timestep_fraction:g}",
                     study="base", theta_deg=30.0, height=height, length_x=length,
                     length_z=length, contact=model, protocol=Protocol(spinup_time=duration))
    sim = ChuteSimulation(case, base_positions=base_positions)
    try:
        sim.set_inclination(30.0)
        steps = int(round(duration / sim.timestep))
        chunk = max(1, int(round(0.01 / sim.timestep)))
        worst = 0.0
        done = 0
        while done < steps:
            sim.run(min(chunk, steps - done), pre=done == 0)
            done += chunk
            sim.contact_force_split()
            worst = max(worst, sim.max_overlap)
    finally:
        sim.close()
    return {"chute_max_overlap": worst, "chute_steps": steps}


def stability_study(normal_stiffness, timestep_fractions, mass_ratios, base_positions,
                    box_length: float, gas: dict | None = None, chute: dict | None = None,
                    restitution: float = 0.88, default_stiffness: float = 2.0e5,
                    default_fraction: float = 0.02) -> xr.Dataset:
    """Run the whole study; a Dataset over (normal_stiffness, timestep_fraction[, pair])."""
    gas = gas or {}
    chute = chute or {}
    kn_values = [float(k) for k in normal_stiffness]
    fractions = [float(f) for f in timestep_fractions]
    pairs = [f"1:{m:g}" for m in [1.0, *mass_ratios]]
    shape = (len(kn_values), len(fractions))
    coll = {k: np.full(shape + (len(pairs),), np.nan) for k in (
        "restitution", "restitution_error", "contact_time_ratio", "max_overlap", "max_overlap_ratio")}
    scalars = {k: np.full(shape, np.nan) for k in (
        "energy_drift", "max_energy_deviation", "collisions_per_particle", "chute_max_overlap")}
    for i, kn in enumerate(kn_values):
        for j, fraction in enumerate(fractions):
            model = ContactModel(normal_stiffness=kn, restitution=restitution,
                                 timestep_fraction=fraction)
            for p, row in enumerate(collision_errors(model, mass_ratios)):
                for key in coll:
                    coll[key][i, j, p] = row[key]
            drift = elastic_gas_drift(kn, fraction, **gas)
            for key in ("energy_drift", "max_energy_deviation", "collisions_per_particle"):
                scalars[key][i, j] = drift[key]
            scalars["chute_max_overlap"][i, j] = chute_overlap(
                kn, fraction, base_positions, box_length, **chute)["chute_max_overlap"]
    ds = xr.Dataset(coords={  # units and long names: analysis.core.variables
        "normal_stiffness": ("normal_stiffness", kn_values),
        "timestep_fraction": ("timestep_fraction", fractions),
        "pair": ("pair", pairs),
    })
    for key, values in coll.items():
        ds[key] = (("normal_stiffness", "timestep_fraction", "pair"), values)
    for key, values in scalars.items():
        ds[key] = (("normal_stiffness", "timestep_fraction"), values)
    stable = ((np.abs(ds["restitution_error"]).max("pair") <= CRITERIA["restitution_error"])
              & (np.abs(ds["contact_time_ratio"] - 1).max("pair") <= CRITERIA["contact_time_error"])
              & (np.abs(ds["max_energy_deviation"]) <= CRITERIA["energy_drift"])
              & (ds["chute_max_overlap"] <= CRITERIA["chute_overlap"]))
    ds["stable"] = stable.astype(np.int8)
    ds["stable"].attrs = {"criteria": "; ".join(f"{k} <= {v:g}" for k, v in CRITERIA.items())}
    ds.attrs.update({"target_restitution": restitution, "default_normal_stiffness": default_stiffness,
                     "default_timestep_fraction": default_fraction,
                     **{f"criterion_{k}": v for k, v in CRITERIA.items()}})
    if default_stiffness in kn_values and default_fraction in fractions:
        i, j = kn_values.index(default_stiffness), fractions.index(default_fraction)
        ds.attrs["default_is_stable"] = int(stable.values[i, j])
        # margin: the largest fraction of any criterion that the default uses up
        usage = {
            "restitution_error": float(np.abs(ds["restitution_error"][i, j]).max()) / CRITERIA["restitution_error"],
            "contact_time_error": float(np.abs(ds["contact_time_ratio"][i, j] - 1).max()) / CRITERIA["contact_time_error"],
            "energy_drift": float(abs(ds["max_energy_deviation"][i, j])) / CRITERIA["energy_drift"],
            "chute_overlap": float(ds["chute_max_overlap"][i, j]) / CRITERIA["chute_overlap"],
        }
        worst = max(usage, key=usage.get)
        ds.attrs["default_criterion_usage"] = usage[worst]
        ds.attrs["default_limiting_criterion"] = worst
        ds.attrs["largest_stable_timestep_fraction"] = max(
            [f for f, ok in zip(fractions, stable.values[i]) if ok], default=float("nan"))

    return describe(ds)
