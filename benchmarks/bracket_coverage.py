"""How often a bracket's certificate holds: the stopping rule on synthetic brackets with a
known steady state (issue 34, :mod:`analysis.dem.synthetic_bracket`).

Each family draws, per bracket, the relaxation time of each start uniformly in the measured
range (τ = 480–1310 (d/g)^½ at H = 25), the statistical inefficiency g in 8–11 and the
per-segment σ(Δy) in 0.027–0.037 d (the four H = 25 mixtures of reference_mixtures), and
applies the driver's rule (:func:`analysis.dem.bracket.decide`) after every segment of 10
(d/g)^½ up to 1500 (d/g)^½.  It prints, per family and rule: the fraction certified, the
fraction of certificates whose interval [min(m − 2e), max(m + 2e)] holds the true Δy*
(:func:`analysis.dem.synthetic_bracket.certified_interval`), whose midpoint lies within
δ = 0.05 and 0.1 d of it, whose f(y) lies within 0.02 (RMS) of f*, the promise (both
margins, 0.1 d and 0.02: ``promise_coverage``), the median RMS miss of the certified f(y),
and the stopping times (5–95 % quantiles).  Families:

* ``targeted 2 %``: the validation run's starts as they stood after their fast transient
  (t ≈ 100–550 (d/g)^½: Δy/ȳ 0.965–0.968 and 0.945–0.946 against a steady value near 0.951,
  i.e. +0.20 / −0.08 d);
* ``targeted 1 %``: the first attempt's (0.9645–0.970 and 0.950–0.952: +0.20 / −0.01 d);
* ``old starts``: heavy_on_bottom_flowing against predicted_above (+0.3 / −2.6 d);
* ``same side``: one start above (+0.3 d), the other at Δy* (0): a straddle is false;
* ``both above``: +0.4 and +0.15 d: a certificate is false, and its value may miss by more
  than the margin.

    python benchmarks/bracket_coverage.py [brackets per family, default 200] [seed]

Results: docs/benchmarks.md ("Bracket stopping rule: coverage").
"""

import dataclasses
import json
import sys
import time

import numpy as np

from analysis.dem.synthetic_bracket import SyntheticBracket, coverage, run_rule
from analysis.fields import steady_state

PROTOCOL = {"min_equilibration_time": 100.0, "segment_time": 10.0, "steady_window": 6}
BRACKET = {"precision": 0.02, "separation_precision": 0.05}
MAX_SEGMENTS = 150
FAMILIES = {"targeted 2 %": (0.20, -0.08), "targeted 1 %": (0.20, -0.01),
            "old starts": (0.3, -2.6), "same side": (0.3, 0.0), "both above": (0.4, 0.15)}


def draw(rng: np.random.Generator, offsets) -> SyntheticBracket:
    return dataclasses.replace(
        SyntheticBracket(), offsets=offsets,
        relaxation_times=tuple(rng.uniform(480.0, 1310.0, 2)),
        inefficiency=float(rng.uniform(8.0, 11.0)),
        separation_noise=float(rng.uniform(0.027, 0.037)))


def main(n: int, seed: int) -> dict:
    results = {}
    for family, offsets in FAMILIES.items():
        for rule in ("sign", "power"):
            rng = np.random.default_rng(seed)
            start = time.perf_counter()
            outcomes = [run_rule(draw(rng, offsets), PROTOCOL, {**BRACKET, "rule": rule},
                                 MAX_SEGMENTS, rng) for _ in range(n)]
            summary = coverage(outcomes)
            summary["seconds"] = time.perf_counter() - start
            if family in ("same side", "both above"):
                summary["false_certificates"] = sum(o.status == steady_state.STEADY
                                                    for o in outcomes)
            results[f"{family} / {rule}"] = summary
            print(f"{family:13s} {rule:5s} " + json.dumps(summary, default=float), flush=True)
    return results


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 34
    main(n, seed)
