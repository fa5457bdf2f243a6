"""The table of the ordering-against-box-size measurement (issue 20, point 1): one row per
run of :mod:`benchmarks.ordering_box` (its ``ordering.json``), as Markdown.

    python benchmarks/ordering_table.py ordering/L6_predicted_below_s2013 ordering/L10_... \\
        > reference/ordering/table.md

Each row: the box, the start and seed, the particles, the equilibration time simulated and
its wall time, the layering amplitude ψ_y (median and largest; the threshold of
:data:`analysis.fields.ordering.LAYERING_THRESHOLD`), the bond order q̄6 (median, largest),
the 1 d bin φ variation (median, largest; the old diagnostic), Δy at the start and the end,
and the ordering status with its onset.  ``--reference FIELDS`` adds how far each run's
Δy and KE/N stay from the reference mixture's first bracket start, segment by segment (a run
of that start reproduces it until its trajectory parts).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from analysis.fields.ordering import LAYERING_THRESHOLD, ordering_status


def load(folder: Path) -> dict:
    doc = json.loads((Path(folder) / "ordering.json").read_text())
    segments = sorted({s["segment"]: s for s in doc["segments"]}.values(), key=lambda s: s["segment"])
    doc["segments"] = segments
    return doc


def column(doc: dict, *names) -> np.ndarray:
    """The first of ``names`` that the records hold (older runs: ``q6_averaged``)."""
    for name in names:
        if name in doc["segments"][0]:
            return np.array([s.get(name, np.nan) for s in doc["segments"]], dtype=float)
    return np.full(len(doc["segments"]), np.nan)


def row(doc: dict) -> dict:
    times = column(doc, "time")
    psi = column(doc, "layering_amplitude")
    q6 = column(doc, "bond_order", "q6_averaged")
    phi = column(doc, "bulk_phi_variation")
    dy = column(doc, "separation")
    status, onset = ordering_status(psi, times)
    return {"box": doc["box"], "start": doc["start"], "seed": doc["seed"],
            "particles": f"{doc['n_flow']} + {doc['n_base']}", "time": times[-1],
            "wall": column(doc, "wall_seconds")[-1], "psi_median": np.nanmedian(psi),
            "psi_max": np.nanmax(psi), "q6_median": np.nanmedian(q6), "q6_max": np.nanmax(q6),
            "phi_median": np.nanmedian(phi), "phi_max": np.nanmax(phi), "dy_first": dy[0],
            "dy_last": dy[-1], "status": status, "onset": onset}


def markdown(rows: list[dict]) -> str:
    lines = [f"| box (d) | start | seed | particles (flow + base) | equilibration simulated | "
             f"wall (s, last leg) | ψ_y median / max (limit {LAYERING_THRESHOLD:g}) | q̄6 median / max | "
             "1 d bin φ variation median / max | Δy first → last (d) | status |",
             "|" + "---|" * 11]
    for r in rows:
        status = r["status"] + (f" at t = {r['onset']:.0f}" if r["status"] == "ordered" else "")
        lines.append(
            f"| {r['box']:g} | {r['start']} | {r['seed']} | {r['particles']} | {r['time']:.0f} | "
            f"{r['wall']:.0f} | {r['psi_median']:.3f} / {r['psi_max']:.3f} | "
            f"{r['q6_median']:.3f} / {r['q6_max']:.3f} | {100 * r['phi_median']:.1f} % / "
            f"{100 * r['phi_max']:.1f} % | {r['dy_first']:.2f} → {r['dy_last']:.2f} | {status} |")
    return "\n".join(lines)


def reference_agreement(doc: dict, fields: Path) -> str:
    """Segment by segment, how far the run's Δy and KE/N lie from the reference's first
    bracket start (the same case: a run of that start follows it until it parts)."""
    import xarray as xr

    with xr.open_dataset(fields) as ds:
        ref_dy = ds["bracket_separation"].values[0]
        ref_ke = ds["bracket_kinetic_energy"].values[0]
    dy, ke = column(doc, "separation"), column(doc, "kinetic_energy")
    n = min(len(dy), len(ref_dy))
    same = np.flatnonzero((np.abs(dy[:n] - ref_dy[:n]) > 1e-12) | (np.abs(ke[:n] - ref_ke[:n]) > 1e-12))
    parted = int(same[0]) if same.size else n
    return (f"{doc['start']} (box {doc['box']:g} d): identical to the reference's first start "
            f"for its first {parted} segments (largest |ΔΔy| there "
            f"{np.abs(dy[:parted] - ref_dy[:parted]).max() if parted else 0:.1e} d); over "
            f"segments {parted}-{n}: |ΔΔy| up to {np.abs(dy[parted:n] - ref_dy[parted:n]).max():.3f} d, "
            f"|ΔKE/N| up to {np.abs(ke[parted:n] - ref_ke[parted:n]).max():.2f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--reference", type=Path, help="the reference mixture's fields.nc")
    args = parser.parse_args(argv)
    docs = [load(folder) for folder in args.runs]
    print(markdown([row(doc) for doc in docs]))
    if args.reference:
        print()
        for doc in docs:
            if doc["start"] == "predicted_below" and doc["box"] == 6:
                print("* " + reference_agreement(doc, args.reference))
    return 0


if __name__ == "__main__":
    sys.exit(main())
