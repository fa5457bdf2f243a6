"""The HTML pages of the report: the page frame, table rows, and the tables themselves
(buoyancy, tables 3–4; the headline table; the case status table).

Each page is one self-contained HTML document (Snakemake's report embeds it as a result);
the verdict classes colour the headline rows.  Cell contents are escaped where they can hold
text from the configuration (case and scene names, notes).
"""

from __future__ import annotations

import html

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import plus_minus
from analysis.fields.bulk_region import LAYERING_LIMIT
from analysis.fields.finished_cases import case_table
from analysis.fields.ordering import LAYERING_THRESHOLD
from analysis.fits.buoyancy import PARTS, reference_friction, reference_inclination
from analysis.report.headline import (
    AGREE,
    CERTIFIED,
    DISAGREE,
    INCONCLUSIVE,
    INSUFFICIENT,
    NOT_CERTIFIED,
    not_measured_line,
    reference_only,
    split_measured,
)

STYLE = ("body{font-family:sans-serif;font-size:13px;margin:1em}"
         "table{border-collapse:collapse;margin:0.5em 0}"
         "td,th{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}"
         "th{background:#eee}.agree{background:#d9f2d9}.disagree{background:#f8d0d0}"
         ".insufficient{background:#f3f3c8}.inconclusive{background:#f3e3c8}.uncertified{background:#e3e3f3}")
#: CSS class of a headline row by its verdict
VERDICT_CLASS = {AGREE: "agree", DISAGREE: "disagree", INSUFFICIENT: "insufficient",
                 INCONCLUSIVE: "inconclusive", NOT_CERTIFIED: "uncertified", CERTIFIED: "agree"}


def html_page(title: str, body: str) -> str:
    """A complete HTML document with the report's style, ``title`` as heading, then ``body``."""
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title>"
            f"<style>{STYLE}</style></head><body><h2>{title}</h2>{body}</body></html>\n")


def table_row(cells, header: bool = False, css_class: str | None = None) -> str:
    """One ``<tr>`` of already formatted cell contents (``<th>`` cells if ``header``)."""
    tag = "th" if header else "td"
    klass = "" if css_class is None else f" class='{css_class}'"
    return f"<tr{klass}>" + "".join(f"<{tag}>{cell}</{tag}>" for cell in cells) + "</tr>"


def table(header, rows, table_id: str | None = None) -> str:
    """A ``<table>`` of a header row (cell contents) and body rows (from :func:`table_row`)."""
    ident = "" if table_id is None else f" id='{table_id}'"
    return f"<table{ident}>{table_row(header, header=True)}{''.join(rows)}</table>"


# ----------------------------------------------------------------------------- tables 3-4
def buoyancy_tables_html(buoyancy: xr.Dataset) -> str:
    """Tables 3 and 4, measured beside the paper, as an HTML page."""
    mu_ref = reference_friction(buoyancy["friction"].values)
    theta_ref = reference_inclination(buoyancy)

    def one_table(title, axis_name, select, paper_table, key_label):
        rows = []
        idx = np.flatnonzero(select)
        keys = sorted(set(buoyancy[axis_name].values[idx].tolist()) | set(paper_table))
        for key in keys:
            hit = [i for i in idx if buoyancy[axis_name].values[i] == key]
            cells = [f"{key:g}"]
            for k, part in enumerate(PARTS):
                var = f"buoyancy_{part}_over_cos_theta"
                if hit:
                    i = hit[0]
                    cells.append(plus_minus(buoyancy[var].values[i], buoyancy[var + "_stderr"].values[i]))
                else:
                    cells.append("not simulated")
                if key in paper_table:
                    entry = paper_table[key][k]
                    cells.append(plus_minus(entry.value, entry.error, 2))
                else:
                    cells.append("—")
            cells.append(buoyancy["steady_state_status"].values[hit[0]] if hit else "")
            rows.append(table_row(cells))
        header = [key_label] + [f"{p} ({source})" for p in ("F_b/cosθ", "F_n/cosθ", "F_t/cosθ")
                                for source in ("DEM", "paper")] + ["status"]
        return f"<h3>{title}</h3>" + table(header, rows)

    t3 = one_table(f"Table 3 analogue (μp = {mu_ref:g})", "theta_deg",
                   buoyancy["friction"].values == mu_ref, paper.BUOYANCY_TABLE3, "θ (deg)")
    t4 = one_table(f"Table 4 analogue (θ = {theta_ref:g}°)", "friction",
                   buoyancy["theta_deg"].values == theta_ref, paper.BUOYANCY_TABLE4, "μp")
    note = ("<p>DEM: mean y contact force per particle over the bulk bins divided by cosθ, "
            f"± block-average standard error ({buoyancy.attrs.get('error_source', '')}). Paper ± as "
            "printed (probably a scatter, not a standard error).</p>")
    return html_page("Buoyancy (tables 3-4)", t3 + t4 + note)


# ----------------------------------------------------------------------------- headline
def headline_html(scene_name: str, rows, coefficients: dict, fields, reference: dict | None = None) -> str:
    """The headline table of the rows with a verdict (and the sources of b and c, and
    flagged cases) as an HTML page; the rows without one as one line under the table.

    With ``reference`` (the reference scene's headline document, :func:`read_reference`) each
    row shows the reference scene's value and verdict of the same quantity beside the
    scene's own, and a second table lists what only the reference scene measures."""
    shown, left_out = split_measured(rows)
    counts = {}
    for r in shown:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    cases = case_table(fields)
    flagged = [c for c in cases if not c["used_in_fits"]]
    intro = [f"<p><b>Scene:</b> {html.escape(scene_name)}. "
             f"<b>Verdicts:</b> " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + ".</p>",
             (f"<p><b>b used by the predictor:</b> {coefficients['b_used']:.4g} "
              f"({html.escape(coefficients['b_source'])}). "
              f"<b>c used:</b> {html.escape(coefficients['c_model'])}.</p>")]
    if "configured" in coefficients.get("c_model_kind", ""):
        intro.append(f"<p class='insufficient'><b>This scene has no usable tracer fit: c is the configured "
                     f"value {coefficients['c_configured']:g}</b> ({html.escape(coefficients['c_source'])}).</p>")
    layered = [c for c in cases if c["layered"]]
    if layered:
        intro.append("<p class='disagree'><b>Layered (ordered) flow suspected:</b> " + ", ".join(
            f"{html.escape(c['study'])}/{html.escape(c['case'])} (bulk φ varies by "
            f"{100 * c['bulk_packing_variation']:.1f} % from bin to bin)" for c in layered)
            + f". A disordered dense flow varies by about 1 % (limit {100 * LAYERING_LIMIT:g} %); a layer "
            "ordered into sliding planes diffuses far less and segregates differently, so its D, T_E, "
            "segregation check and profiles are not those of the flow the paper models (a small "
            "periodic box favours it: compare a larger box).</p>")
    ordered = [c for c in cases if c["ordering_status"] == "ordered"]
    if ordered:
        intro.append("<p class='disagree'><b>Ordered into planes (never certified, left out of "
                     "every fit):</b> " + ", ".join(
                         f"{html.escape(c['study'])}/{html.escape(c['case'])} (layering amplitude "
                         f"up to {c['layering_amplitude_max']:.2f} against the limit "
                         f"{LAYERING_THRESHOLD:g}, first above it at t = {c['ordering_onset_time']:.0f})"
                         for c in ordered) + ". The bulk particles sit in planes normal to y: the "
                     "flow the paper models is disordered.</p>")
    if flagged:
        intro.append("<p class='disagree'><b>Cases without a steady state (shown in the figures, "
                     "left out of the fits):</b> " + ", ".join(
                         f"{html.escape(c['study'])}/{html.escape(c['case'])} ({html.escape(c['steady_state_status'])})"
                         for c in flagged) + "</p>")
    else:
        intro.append("<p>Every case reached a steady state.</p>")
    def reference_cell(r):
        ref = r.get("reference")
        return "—" if ref is None else f"{html.escape(ref['measured'])} ({html.escape(ref['verdict'])})"

    with_reference = reference is not None and reference.get("scene") != scene_name
    body = [table_row([html.escape(r["quantity"]), html.escape(r["paper"]), html.escape(r["measured"]),
                       f"<b>{html.escape(r['verdict'])}</b>"]
                      + ([reference_cell(r)] if with_reference else [])
                      + [html.escape(r["section"]), html.escape(r["note"])],
                      css_class=VERDICT_CLASS.get(r["verdict"], ""))
            for r in shown]
    legend = ("<p>agree: |measured − paper| ≤ 2σ (σ combines the measured standard error and the "
              "paper's ± or half its last digit); inconclusive: sign test within 2σ of zero; not "
              "certified: measured on a mixture whose bracket starts did not agree by its longest "
              "equilibration (steady_one_sided), the verdict it would have is in the note; a mixture's "
              "own steady state is certified once its bracket's two starts agreed, else the note "
              "says how far apart they ended and the time they would need.</p>")
    header = (["quantity", "paper", "measured", "verdict"]
              + ([f"reference scene ({html.escape(reference['scene'])})"] if with_reference else [])
              + ["where", "note"])
    headline_table = table(header, body, table_id="headline-table")
    line = not_measured_line(left_out)
    missing = f"<p id='not-measured'>{html.escape(line)}.</p>" if line else ""
    return html_page(f"Headline: the paper's numbers against scene {scene_name}",
                     "".join(intro) + headline_table + missing + legend
                     + (reference_html(rows, reference) if with_reference else ""))


def reference_html(rows, reference: dict) -> str:
    """Where the reference scene's values come from, and a table of the quantities only it
    measures (its rows whose key this scene's rows with a verdict do not have)."""
    provenance = reference.get("provenance", {})
    origin = ", ".join(f"{k}: {html.escape(str(v))}" for k, v in provenance.items())
    text = (f"<h3 id='reference'>Reference scene</h3><p>The column 'reference scene' holds the values of "
            f"the committed run of scene {html.escape(reference['scene'])} ("
            + html.escape(", ".join(reference.get("files") or ["reference/headline.json"]))
            + (f"; {origin}" if origin else "") + ") for the same quantity; — where it has none.</p>")
    extra = reference_only(rows, reference)
    if not extra:
        return text
    body = [table_row([html.escape(r["quantity"]), html.escape(r["paper"]), html.escape(r["measured"]),
                       f"<b>{html.escape(r['verdict'])}</b>", html.escape(r["section"]), html.escape(r["note"])],
                      css_class=VERDICT_CLASS.get(r["verdict"], "")) for r in extra]
    return (text + "<p>Measured by the reference scene only:</p>"
            + table(["quantity", "paper", "reference scene", "verdict", "where", "note"], body,
                    table_id="reference-only"))


def ordering_cell(row: dict) -> str:
    """The ordering status of a case-table row, with its largest layering amplitude."""
    status = row["ordering_status"]
    if status == "not_measured":
        return "not measured"
    text = f"{status} (ψ_y ≤ {row['layering_amplitude_max']:.2f})"
    if status == "ordered":
        text = f"ordered at t = {row['ordering_onset_time']:.0f} (ψ_y up to {row['layering_amplitude_max']:.2f})"
    return text


def case_status_html(fields) -> str:
    """Every DEM case with its parameters, steady-state status and run times, as an HTML page."""
    header = ["study", "case", "θ", "μp", "m_H", "f_T", "steady-state status", "in fits",
              "simulated time", "production time", "wall s", "bulk φ variation", "ordering",
              "bracket"]
    body = [table_row([r["study"], r["case"], f"{r['theta_deg']:g}", f"{r['friction']:g}",
                       f"{r['mass_ratio']:g}", f"{r['heavy_fraction_total']:g}",
                       r["steady_state_status"], "yes" if r["used_in_fits"] else "no (flagged)",
                       f"{r['simulated_time']:.4g}", f"{r['production_time']:.4g}",
                       f"{r['wall_seconds']:.4g}",
                       f"{100 * r['bulk_packing_variation']:.1f} %" + (" (layered?)" if r["layered"] else ""),
                       ordering_cell(r), r["bracket_forecast"] or "-"],
                      css_class=None if r["used_in_fits"] else "disagree")
            for r in case_table(fields)]
    return html_page("DEM cases and their steady-state status",
                     table(header, body, table_id="case-status"))
