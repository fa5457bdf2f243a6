"""Headline rows of the error against run time (the campaign's own question)."""

from __future__ import annotations

import xarray as xr

from analysis.report.headline.common import _row


def error_against_run_time_rows(error_against_run_time: xr.Dataset | None) -> list[dict]:
    if error_against_run_time is None:
        return []
    a = error_against_run_time.attrs
    target = a["target_relative_error"]
    rows = []
    for name in ("b", "c"):
        if not a.get(f"{name}_prefixes_with_error"):
            continue
        need = a[f"{name}_wall_seconds_to_target"]
        rows.append(_row(f"wall time to {100 * target:g} % on {name}", "—",
                         f"{need:.3g} s (this run: {a[f'{name}_wall_seconds_run']:.3g} s, "
                         f"{100 * a[f'{name}_relative_error_final']:.2g} %)",
                         "information", f"σ ∝ t^-½ extrapolated from {a[f'{name}_prefixes_with_error']} "
                         f"prefix(es); includes {a[f'{name}_overhead_wall_seconds']:.3g} s of spin-up/equilibration",
                         "error against run time", f"wall_time_to_target/{name}"))
    return rows
