"""Where a scene's bracketed mixtures stand while they run or lie packed: the forecast of
each (:mod:`analysis.fields.bracket_forecast`) from its two starts' checkpoints.

A bracket runs for hours and across sessions (:mod:`analysis.campaign.pack`); whether it
will certify within its budget (``protocol.max_equilibration_time``) is read off the Δy
histories its starts commit with every checkpoint
(``results/<scene>/checkpoints/mixture/<case>/<start>/``), read only, with the case's own
``bracket.separation_precision`` and ``protocol.segment_time``:
``python -m analysis.campaign forecast --scene <scene>``.  The same checkpoints say
whether each start's layer has ordered so far (:func:`analysis.fields.ordering.ordering_status`
of its ψ_y per segment): an ordered start is never certified, so a run that orders is
better stopped than continued.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.campaign.adopt import effective_case_configs
from analysis.dem.checkpoint import read_committed_state
from analysis.fields.bracket_forecast import (
    CLOSING,
    CROSSED,
    LEVELLING_OFF,
    BracketForecast,
    forecast,
)
from analysis.fields.ordering import LAYERING_THRESHOLD, NOT_MEASURED, ordering_status


def separation_history(equilibration: dict) -> tuple[list, int | None]:
    """Δy per segment and the bracket's window (None before its first verdict) of a start's
    committed equilibration: the running record (``separations``, ``bracket``) while it runs,
    its result (``equilibration_separation``, ``bracket_window``) once it has ended and the
    start is in production; none yet (None: a checkpoint written before the first segment
    of equilibration has been recorded)."""
    if equilibration is None:
        return [], None
    if "separations" in equilibration:
        return equilibration["separations"], (equilibration.get("bracket") or {}).get(
            "bracket_window")
    return equilibration["equilibration_separation"], equilibration.get("bracket_window")


def layering_history(equilibration: dict) -> list:
    """ψ_y per segment of a start's committed equilibration (running record or result);
    empty for a checkpoint written without the ordering measure or before the first
    segment (``equilibration`` None)."""
    if equilibration is None:
        return []
    if "separations" in equilibration:
        return [record["layering_amplitude"] for record in equilibration.get("ordering", [])]
    return list(equilibration.get("equilibration_layering_amplitude", []))


def checkpoint_ordering(case_directory, config: dict) -> dict[str, tuple[str, float, float]]:
    """{start: (status, onset, largest ψ_y)} of each start of the bracket ``config`` with a
    committed checkpoint in ``case_directory``: ``ordered`` / ``disordered`` as
    :func:`ordering_status` decides it over the segments so far (onset in (d/g)^½ of
    equilibration), ``not_measured`` without ψ_y records."""
    out = {}
    for start in config["bracket"]["starts"]:
        state = read_committed_state(Path(case_directory) / start)
        if state is None:
            continue
        amplitudes = np.asarray(layering_history(state["equilibration"]), dtype=float)
        times = config["protocol"]["segment_time"] * np.arange(1, amplitudes.size + 1)
        status, onset = ordering_status(amplitudes, times)
        largest = float(np.nanmax(amplitudes)) if np.isfinite(amplitudes).any() else np.nan
        out[start] = (status, onset, largest)
    return out


def checkpoint_forecast(case_directory, config: dict) -> BracketForecast | None:
    """The forecast of the bracketed mixture ``config`` (:func:`case_config`) from the
    checkpoints in ``case_directory``; None until both starts have committed enough
    segments."""
    states = [read_committed_state(Path(case_directory) / start)
              for start in config["bracket"]["starts"]]
    if any(s is None for s in states):
        return None
    histories = [separation_history(s["equilibration"]) for s in states]
    series = [np.asarray(separations, dtype=float) for separations, _ in histories]
    n = min(len(s) for s in series)  # one start may have committed a segment more
    window = int(histories[0][1] or config["protocol"]["steady_window"])
    if n < max(window, 4):
        return None
    times = config["protocol"]["segment_time"] * np.arange(1, n + 1)
    return forecast(times, series[0][:n], series[1][:n], window,
                    float(config["bracket"]["separation_precision"]))


def checkpoint_straddle(case_directory, config: dict) -> dict:
    """The powered straddle test's last verdict on the bracket ``config`` as its first start
    committed it (``bracket_start_offset_z``, ``bracket_missing_start``); empty before the
    first verdict or under the sign rule."""
    state = read_committed_state(Path(case_directory) / config["bracket"]["starts"][0])
    verdict = ((state or {}).get("equilibration") or {}).get("bracket") or {}
    return verdict if "bracket_missing_start" in verdict else {}


def scene_forecasts(scene: dict, results: Path) -> dict[str, tuple]:
    """{case: (forecast, its longest equilibration, ordering of each start, straddle
    verdict)} of every bracketed mixture of the scene with checkpoints under ``results`` (the
    scene's results folder); the forecast None for one not far enough yet."""
    out = {}
    for name, config in effective_case_configs(scene)[0].get("mixture", {}).items():
        directory = Path(results) / "checkpoints" / "mixture" / name
        if config.get("certification") == "bracket" and directory.is_dir():
            out[name] = (checkpoint_forecast(directory, config),
                         float(config["protocol"]["max_equilibration_time"]),
                         checkpoint_ordering(directory, config),
                         checkpoint_straddle(directory, config))
    return out


def format_straddle(name: str, verdict: dict, crossed: bool = False) -> str:
    """'powered straddle test: offset z +3.51 / +0.40, missing start below (…)'; with
    ``crossed`` (the forecast's outlook: the starts have passed each other) a missing start
    is not a start on the wrong side, and no new pair is advised."""
    z = " / ".join(f"{v:+.2f}" for v in verdict["bracket_start_offset_z"])
    missing = verdict["bracket_missing_start"]
    advice = {"none": "it straddles",
              "both": "neither start has moved yet",
              }.get(missing, "if it stays so, stop the pair and aim a new one at it: "
                             f"python -m analysis.campaign retarget --case {name}")
    if crossed and missing in ("above", "below"):
        advice = ("but the starts have crossed, so the steady state lies within their wander: "
                  "a new pair would not help, longer windows would")
    return f"powered straddle test: offset z {z}, missing start {missing} ({advice})"


def format_ordering(ordering: dict) -> str:
    """'ordering: <start> disordered (ψ_y ≤ 0.21), …' of :func:`checkpoint_ordering`."""
    parts = []
    for start, (status, onset, largest) in ordering.items():
        if status == NOT_MEASURED:
            parts.append(f"{start} not measured")
        else:
            onset_text = f" since t = {onset:.0f}" if np.isfinite(onset) else ""
            parts.append(f"{start} {status}{onset_text} (ψ_y ≤ {largest:.2f})")
    return f"ordering (threshold {LAYERING_THRESHOLD:g}): " + ", ".join(parts)


def format_forecasts(forecasts: dict) -> str:
    """One paragraph per case of :func:`scene_forecasts`: its forecast and whether it falls
    within its longest equilibration."""
    if not forecasts:
        return "no bracketed mixture of this scene has checkpoints"
    lines = []
    for name, (result, limit, ordering, straddle) in forecasts.items():
        if result is None:
            lines.append(f"{name}: too few segments committed for a forecast")
        else:
            end = result.total_time_to_agree()
            within = ("within" if end <= limit else "beyond") + f" its {limit:.0f} (d/g)^½"
            named = result.outlook in (CLOSING, LEVELLING_OFF) and result.relaxation_determined()
            beyond = named and end > limit
            lines.append(f"{name} ({result.outlook}): {result.summary()}"
                         + (f"; agreement on that relaxation {within}" if named else "")
                         + (f" (to go on past it: extend_equilibration: {{{name}: <time>}}; "
                            "its checkpoint at the cap is kept)" if beyond else ""))
        if ordering:
            lines.append(f"  {format_ordering(ordering)}")
        if straddle:
            crossed = result is not None and result.outlook == CROSSED
            lines.append(f"  {format_straddle(name, straddle, crossed)}")
    return "\n".join(lines)
