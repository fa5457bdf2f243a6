"""A picture of each mixture's layer: its final configuration seen from the side (issue 35).

Each panel is the production start's final configuration (:mod:`analysis.fields.snapshot`)
projected on the x–y plane (x the flow direction, y the height above the base), every
particle a disc of its radius, drawn from the back (large z) to the front so that the nearest
particles cover the ones behind them, as a camera looking along −z would see the layer; light
particles pale, heavy ones dark, the frozen base grey. The base and the free surface are the
lower and upper edges of the particles. A mixture run before the snapshot was recorded
(issue 35) has a panel that says so: its picture is not available.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from analysis.fields.snapshot import frames, has_snapshot, separation
from analysis.report.figures.common import save_figure

#: fill colour of each species
SPECIES_COLOUR = {"light": "#f2c94c", "heavy": "#1f4e9c", "base": "#8c8c8c"}


def draw_frame(ax, frame) -> None:
    """One configuration as discs on ``ax`` (x horizontal, y vertical, in d)."""
    order = np.argsort(-frame.position[:, 2])  # farthest (large z) first
    x, y = frame.position[order, 0], frame.position[order, 1]
    diameter = 2 * frame.radius[order]
    colours = [SPECIES_COLOUR.get(s, "#d62728") for s in frame.species[order]]
    ax.add_collection(EllipseCollection(diameter, diameter, np.zeros_like(diameter),
                                        units="xy", offsets=np.column_stack([x, y]),
                                        offset_transform=ax.transData, facecolors=colours,
                                        edgecolors="black", linewidths=0.15))
    low, high = frame.box_low, frame.box_high
    top = float(np.max(y + frame.radius[order]))
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(min(low[1], float(np.min(y - frame.radius[order]))) - 0.5, top + 1.0)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x$ [$d$]")


def draw_layers(cases: dict, path) -> str:
    """Side views of the mixtures: ``cases`` maps a case name to its fields Dataset (or to
    None when it could not be read); one panel each, left to right."""
    names = list(cases)
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(1.6 * max(1, len(names)) + 0.6, 6.0),
                             squeeze=False)
    for ax, name in zip(axes[0], names):
        ds = cases[name]
        if ds is None or not has_snapshot(ds):
            ax.text(0.5, 0.5, "picture not\navailable\n(run before\nthe snapshot\nwas recorded)",
                    ha="center", va="center", transform=ax.transAxes, fontsize=8, color="0.3")
            ax.set_axis_off()
            ax.set_title(name.replace("_", "\n"), fontsize=7)
            continue
        frame = frames(ds, name)[0]
        draw_frame(ax, frame)
        ax.set_title(f"{name.replace('_', chr(10))}\n{frame.info['start']}, "
                     f"t = {frame.time:.0f}\n" + r"$\Delta y$" + f" = {separation(frame):.2f} d",
                     fontsize=7)
    for ax in axes[0, len(names):]:
        ax.set_visible(False)
    drawn = [ax for ax in axes[0, :len(names)] if ax.axison]
    if drawn:  # one height scale for every layer drawn, labelled on the first
        low = min(ax.get_ylim()[0] for ax in drawn)
        high = max(ax.get_ylim()[1] for ax in drawn)
        for ax in drawn:
            ax.set_ylim(low, high)
        drawn[0].set_ylabel(r"$y$ [$d$]")
        for ax in drawn[1:]:
            ax.tick_params(labelleft=False)
    handles = [plt.Line2D([], [], ls="", marker="o", mfc=c, mec="black", label=s)
               for s, c in SPECIES_COLOUR.items()]
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False,
               bbox_to_anchor=(0.5, -0.02))
    fig.suptitle("Final configuration of each mixture, side view (flow to the right)", y=1.0)
    return save_figure(fig, path)
