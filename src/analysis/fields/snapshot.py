"""The final configuration of a mixture's layer, stored in its fields file (issue 35).

Each start of a mixture (both starts of a bracket) ends with a snapshot of every particle:
its species (light, heavy, base), position, velocity and radius, by atom ID, and the box.
The fields file carries them as the ``layer_*`` variables over the dimensions ``snapshot``
(the start), ``particle`` (the atom ID) and ``component`` (x, y, z), so that a published
mixture keeps its picture wherever its fields file goes; :func:`frames` turns them into
:class:`analysis.core.extxyz.Frame` objects, written for OVITO by
:func:`analysis.core.extxyz.write_extxyz` (rule ``draw_layers``) and drawn as a side view in
the report (:mod:`analysis.report.figures.layers`).

x is the flow direction, y the height above the base (normal to it), z the spanwise
direction; x and z are periodic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from analysis.core.extxyz import Frame, write_extxyz

#: LAMMPS atom types of the campaign (lammps_inputs/chute_protocol.lmp) and their species
SPECIES = {1: "light", 2: "heavy", 3: "base"}
COMPONENTS = ("x", "y", "z")
#: the variables of a snapshot in a fields file
VARIABLES = ("layer_type", "layer_position", "layer_velocity", "layer_radius", "layer_time",
             "layer_box_low", "layer_box_high")


def has_snapshot(ds: xr.Dataset) -> bool:
    """Whether the fields file holds the final configuration of its starts."""
    return all(name in ds.variables for name in VARIABLES)


def snapshot_dataset(captures: list[dict], starts: list[str]) -> xr.Dataset:
    """The ``layer_*`` variables of the starts' final configurations.

    ``captures``: one dict per start (:func:`analysis.dem.snapshot.capture`) with ``ids``,
    ``type``, ``position``, ``velocity``, ``radius`` (by atom ID), ``time``, ``box_low`` and
    ``box_high``; every start must hold the same atom IDs."""
    if len(captures) != len(starts) or not captures:
        raise ValueError(f"{len(captures)} snapshots for the starts {starts}")
    ids = np.asarray(captures[0]["ids"], dtype=np.int64)
    for start, capture in zip(starts, captures):
        if not np.array_equal(np.asarray(capture["ids"]), ids):
            raise ValueError(f"snapshot of start {start}: atom IDs differ from start {starts[0]}'s")
        unknown = set(np.unique(capture["type"]).tolist()) - set(SPECIES)
        if unknown:
            raise ValueError(f"snapshot of start {start}: atom types {sorted(unknown)} are not "
                             f"among {sorted(SPECIES)}")

    def stack(key, dtype):
        return np.stack([np.asarray(c[key], dtype=dtype) for c in captures])

    ds = xr.Dataset(
        {"layer_type": (("snapshot", "particle"), stack("type", np.int8)),
         "layer_position": (("snapshot", "particle", "component"), stack("position", np.float32)),
         "layer_velocity": (("snapshot", "particle", "component"), stack("velocity", np.float32)),
         "layer_radius": (("snapshot", "particle"), stack("radius", np.float32)),
         "layer_time": ("snapshot", stack("time", float)),
         "layer_box_low": (("snapshot", "component"), stack("box_low", float)),
         "layer_box_high": (("snapshot", "component"), stack("box_high", float))},
        coords={"snapshot": ("snapshot", list(starts)), "particle": ("particle", ids),
                "component": ("component", list(COMPONENTS))})
    ds["layer_type"].attrs.update(flag_values=np.array(sorted(SPECIES), dtype=np.int8),
                                  flag_meanings=" ".join(SPECIES[k] for k in sorted(SPECIES)))
    return ds


def frames(ds: xr.Dataset, case: str = "") -> list[Frame]:
    """The snapshot of each start as a :class:`Frame` (the production start first)."""
    if not has_snapshot(ds):
        raise ValueError(f"{case or 'fields file'}: no final configuration (layer_* variables); "
                         "it was run before the snapshot was recorded")
    out = []
    for k, start in enumerate(ds["snapshot"].values):
        types = ds["layer_type"].values[k].astype(int)
        low, high = ds["layer_box_low"].values[k], ds["layer_box_high"].values[k]
        position = ds["layer_position"].values[k].astype(float)
        for axis in (0, 2):  # periodic: into the box (a no-op for positions wrapped at capture)
            position[:, axis] = low[axis] + np.mod(position[:, axis] - low[axis],
                                                   high[axis] - low[axis])
        out.append(Frame(
            species=np.array([SPECIES[t] for t in types]),
            position=position,
            velocity=ds["layer_velocity"].values[k].astype(float),
            radius=ds["layer_radius"].values[k].astype(float),
            ids=ds["particle"].values.astype(int),
            box_low=low, box_high=high,
            periodic=(True, False, True), time=float(ds["layer_time"].values[k]),
            info={"case": case or str(ds.attrs.get("case", "")), "start": str(start),
                  "theta_deg": f"{float(ds.attrs.get('theta_deg', np.nan)):g}",
                  "mass_ratio": f"{float(ds.attrs.get('mass_ratio', np.nan)):g}",
                  "heavy_fraction": f"{float(ds.attrs.get('heavy_fraction_total', np.nan)):g}"}))
    return out


def separation(frame: Frame) -> float:
    """Δy of a snapshot: mean height of its light minus its heavy particles (d)."""
    y = frame.position[:, 1]
    return float(y[frame.species == "light"].mean() - y[frame.species == "heavy"].mean())


#: the index of a folder of layer files
LAYERS_INDEX = "README.md"


def write_layer_files(cases: dict, folder) -> dict:
    """Write ``<case>.xyz`` (one frame per start, OVITO opens it as a sequence) into
    ``folder`` for every case of ``cases`` (name: fields Dataset) that holds a snapshot, and
    an index (:data:`LAYERS_INDEX`) naming each case's file or saying that its picture is
    not available; return {case: what was written}."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    states, lines = {}, [
        "# Final configurations of the mixtures", "",
        "Extended XYZ (OVITO, ASE, VMD): species (light, heavy, base), position, velocity and",
        "radius of every particle, by atom ID; x the flow direction, y normal to the base, z",
        "spanwise; one frame per start of the mixture (the production start first).", "",
        "| case | file | starts | time [(d/g)^0.5] |", "|---|---|---|---|"]
    for name, ds in cases.items():
        if not has_snapshot(ds):
            states[name] = "not available (run before the final configuration was recorded)"
            lines.append(f"| {name} | not available: run before the final configuration was "
                         "recorded | | |")
            continue
        layer = frames(ds, name)
        write_extxyz(folder / f"{name}.xyz", layer)
        states[name] = f"{name}.xyz ({len(layer)} frames, {len(layer[0].species)} particles)"
        lines.append(f"| {name} | [{name}.xyz]({name}.xyz) | "
                     f"{', '.join(f.info['start'] for f in layer)} | "
                     f"{', '.join(f'{f.time:.0f}' for f in layer)} |")
    (folder / LAYERS_INDEX).write_text("\n".join(lines) + "\n")
    return states
