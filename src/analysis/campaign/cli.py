"""Command line of the campaign: ``python -m analysis.campaign estimate|case|publish|pack|unpack|forecast|retarget|flow-series``.

The cost of a scene before launch (:mod:`analysis.campaign.cost_estimate`), the
configuration of one case as its simulate job receives it (:mod:`analysis.campaign.config`),
a finished scene's small outputs copied into a folder (:mod:`analysis.campaign.publish`), or a
half-run scene packed to continue in another checkout (:mod:`analysis.campaign.pack`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from analysis.campaign.adopt import effective_case_configs
from analysis.campaign.config import (
    STUDIES,
    SceneError,
    case_configs,
    get_scene,
    load_config,
)
from analysis.campaign.cost_estimate import (
    calibration,
    estimate,
    figure_set_estimate,
    format_estimate,
    format_figure_set,
)
from analysis.campaign.flow_series import FlowSeriesError, write_flow_series
from analysis.campaign.pack import PackError, pack, unpack
from analysis.campaign.progress import format_forecasts, scene_forecasts
from analysis.campaign.publish import PublishError, publish
from analysis.campaign.retarget import (
    RetargetError,
    format_record,
    retarget_case,
    retarget_published,
)


def main(argv: list[str] | None = None) -> int:
    """``python -m analysis.campaign estimate|case|publish``: the cost of a scene before
    launch, the configuration of one case (what its simulate job receives), or a finished
    scene's small outputs copied into a folder (:mod:`analysis.campaign.publish`)."""
    parser = argparse.ArgumentParser(prog="python -m analysis.campaign")
    parser.add_argument("--config", default="config.yaml", help="the configuration file")
    sub = parser.add_subparsers(dest="command", required=True)
    est = sub.add_parser("estimate", help="atoms, steps by phase and wall time of every "
                                          "pending DEM job, and the campaign's wall time")
    est.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    est.add_argument("--cores", type=int, default=os.cpu_count() or 1,
                     help="cores the campaign runs on (default: this machine's)")
    est.add_argument("--results", default="results", help="results folder (default results)")
    est.add_argument("--all", action="store_true",
                     help="every case of the scene, finished or not")
    est.add_argument("--recalibrate", action="store_true",
                     help="measure this machine's throughput again")
    est.add_argument("--figure-set", action="store_true",
                     help="the price of the paper's figure set (the reference scene, then "
                          "every mixture of reference_mixtures, as configured) on --cores "
                          "and on --cluster-cores")
    est.add_argument("--cluster-cores", type=int, default=64,
                     help="with --figure-set: the cores of a cluster allocation (SLURM "
                          "profile; default 64)")
    pub = sub.add_parser("publish", help="copy a finished scene's small outputs (headline, "
                                         "coefficients, summaries, figures) into a folder")
    pub.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    pub.add_argument("--results", default="results", help="results folder (default results)")
    pub.add_argument("--to", required=True, type=Path, help="destination folder, e.g. reference")
    pub.add_argument("--snakemake-log", type=Path,
                     help="the run's Snakemake log (.snakemake/log/…): its wall time is recorded")
    pub.add_argument("--with-fields", action="store_true", help="also the per-case fields files")
    pub.add_argument("--notes", type=Path, help="a Markdown file put under the README's heading")
    pk = sub.add_parser("pack", help="pack a half-run scene (checkpoints, finished outputs and "
                                     "Snakemake's records of them) to continue it elsewhere")
    pk.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    pk.add_argument("--to", required=True, type=Path, help="the archive to write (.tar.gz)")
    pk.add_argument("--workdir", type=Path, default=Path("."), help="the campaign's folder")
    un = sub.add_parser("unpack", help="unpack a pack into a fresh checkout, then run the same "
                                       "snakemake command there")
    un.add_argument("archive", type=Path)
    un.add_argument("--workdir", type=Path, default=Path("."), help="the campaign's folder")
    un.add_argument("--merge", action="store_true",
                    help="into a checkout of the same commit that already runs a campaign: "
                         "skip the files both hold with the same bytes (the rough base); "
                         "any other existing file still refuses the unpack")
    fc = sub.add_parser("forecast", help="how far the two starts of each running or packed "
                                         "bracket are from agreeing, and the time they need")
    fc.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    fc.add_argument("--results", default="results", help="results folder (default results)")
    rt = sub.add_parser("retarget", help="record a stopped targeted pair that cannot straddle "
                                         "its steady state and aim a new pair at the estimate "
                                         "it gives (analysis.campaign.retarget)")
    rt.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    rt.add_argument("--case", required=True, help="mixture case name, e.g. theta25_mH3_fT0.75")
    rt.add_argument("--results", default="results", help="results folder (default results)")
    rt.add_argument("--published", action="store_true",
                    help="from the case's published, uncertified fields file (adopt_from) "
                         "instead of its checkpoints")
    fs = sub.add_parser("flow-series", help="write the v_x, n and kinetic-energy segment series "
                                            "of a running or packed bracket from its checkpoints, "
                                            "for a published case without series of its own "
                                            "(analysis.campaign.flow_series)")
    fs.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    fs.add_argument("--case", required=True, help="mixture case name, e.g. theta25_mH3_fT0.5")
    fs.add_argument("--results", default="results", help="results folder (default results)")
    fs.add_argument("--to", required=True, type=Path,
                    help="folder the file <case>.nc goes to (the scene's flow_series_from)")
    one = sub.add_parser("case", help="print the configuration of one case as JSON")
    one.add_argument("--scene", help="scene of config.yaml (default: its `scene`)")
    one.add_argument("--study", required=True, choices=STUDIES)
    one.add_argument("--case", required=True, help="case name, e.g. theta25_mu0.5")
    args = parser.parse_args(argv)
    if args.command == "estimate" and min(args.cores, args.cluster_cores) < 1:
        parser.error(f"--cores must be at least 1, got {args.cores}")
    if args.command == "unpack":  # needs no scene: the pack names its own folders
        try:
            members = unpack(args.archive, args.workdir, merge=args.merge)
        except (PackError, OSError) as error:
            parser.exit(2, f"{error}\n")
        print(f"{len(members)} files unpacked into {args.workdir}; run the same snakemake "
              "command to continue")
        return 0
    try:
        config = load_config(args.config)
        name, scene = get_scene(config, args.scene)
    except SceneError as error:
        parser.exit(2, f"{error}\n")
    if args.command == "publish":
        try:
            provenance = publish(Path(args.results) / name, args.to, args.snakemake_log,
                                 args.with_fields, args.notes.read_text() if args.notes else "",
                                 case_configs=case_configs(scene),
                                 replace=set(scene.get("rerun_published") or []))
        except (PublishError, OSError) as error:
            parser.exit(2, f"{error}\n")
        print(json.dumps(provenance, indent=1))
        return 0
    if args.command == "pack":
        try:
            print(json.dumps(pack(args.workdir, name, args.to), indent=1))
        except (PackError, OSError) as error:
            parser.exit(2, f"{error}\n")
        return 0
    if args.command == "forecast":
        try:
            forecasts = scene_forecasts(scene, Path(args.results) / name)
        except (OSError, ValueError, KeyError) as error:
            parser.exit(2, f"{error}\n")
        print(format_forecasts(forecasts))
        return 0
    if args.command == "retarget":
        try:
            if args.published:
                path, record = retarget_published(name, scene, args.case)
                moved = None
            else:
                path, moved, record = retarget_case(name, scene, args.case,
                                                    Path(args.results) / name)
        except (RetargetError, OSError) as error:
            parser.exit(2, f"{error}\n")
        print(format_record(record))
        print(f"record written to {path} (commit it)"
              + (f"; the old checkpoints are in {moved}" if moved else
                 f"; it takes effect with rerun_published: [{args.case}]"))
        return 0
    if args.command == "flow-series":
        cases = case_configs(scene).get("mixture", {})
        if args.case not in cases:
            parser.exit(2, f"scene {name} has no mixture case {args.case!r}\n")
        try:
            path = write_flow_series(cases[args.case], Path(args.results) / name / "checkpoints"
                                     / "mixture" / args.case, args.to)
        except (FlowSeriesError, OSError) as error:
            parser.exit(2, f"{error}\n")
        print(f"flow series written to {path} (commit it; the scene's flow_series_from names "
              "its folder)")
        return 0
    if args.command == "case":
        cases = case_configs(scene).get(args.study, {})
        if args.case not in cases:
            parser.exit(2, f"scene {name} has no {args.study} case {args.case!r}; its "
                           f"{args.study} cases are {', '.join(cases) or '(none)'}\n")
        adopted = effective_case_configs(scene)[1].get(args.study, {})
        if args.case in adopted:  # a published case keeps what it ran with (adopt_from)
            print(f"# {args.study} case {args.case} is adopted from {adopted[args.case][0]}: "
                  "the configuration it ran with", file=sys.stderr)
            print(json.dumps(adopted[args.case][1], indent=1, sort_keys=True))
            return 0
        print(json.dumps(cases[args.case], indent=1, sort_keys=True))
        return 0
    if args.figure_set:
        print(format_figure_set(figure_set_estimate(
            config, sorted({args.cores, args.cluster_cores}),
            calibration(refresh=args.recalibrate))))
        return 0
    result = estimate(config, name, args.cores, Path(args.results), everything=args.all,
                      calib=calibration(refresh=args.recalibrate))
    print(format_estimate(result))
    return 0
