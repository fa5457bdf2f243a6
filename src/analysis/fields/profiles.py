"""Time-averaged per-bin fields of a chute-flow case and their NetCDF form (§2, §4).

Bins are slabs of width Δy along y (y = 0 at the top of the base).  For every block b of the
production window the DEM driver supplies per-bin block means; this module turns them into
the fields of the paper, each with a block-average standard error:

* ``packing_fraction``     φ = n V_p, n the number density of centres, V_p = π/6
* ``heavy_fraction``       f = n_H / (n_H + n_L)                         (jackknife error)
* ``velocity_x`` (+ ``_heavy``, ``_light``)
* ``shear_stress``         τ_xy = -(1/V_bin) Σ_i S_xy,i, the paper's sign (eq. 3.32):
                           τ_xy = -sinθ ∫_y^H φ ρ dy < 0
* ``normal_stress_yy``     σ_yy = (1/V_bin) Σ_i S_yy,i (Cauchy sign, compressive < 0):
                           σ_yy = -cosθ ∫_y^H φ ρ dy
* ``pressure``             P = -(1/3V_bin) Σ_i (S_xx + S_yy + S_zz)
  (S_i is LAMMPS' per-atom stress × volume, contact virial plus kinetic part about the
  local mean velocity, so these are the full stresses of the bin)
* ``shear_rate``           γ̇ = dv_x/dy (central differences)
* ``viscosity``            η = |τ_xy| / γ̇                                (eq. 3.39, jackknife)
* ``diffusivity_heavy``/``_light``  D = ½ dMSD_y/dτ by starting bin (fig 7)
* ``granular_temperature`` T_K = ½ [f m_H u_H² + (1 - f) m_L u_L²] (eq. 4.1), u_s² the mean
  square of the fluctuation velocity (all three components) of species s about the local
  mean-velocity profile (a linear fit of v against y inside each bin, so the mean shear
  across a bin is not counted as fluctuation).  The paper calls u_H, u_L "the r.m.s.
  fluctuation velocities" without saying total or per component; the full vector is its
  most likely meaning (½ m u² is then the fluctuation kinetic energy per particle) and is
  what is computed.  A per-component u² (the kinetic-theory temperature) is 1/3 of it.
* ``contact_force_y``, ``_normal``, ``_tangential``: mean y-force from contacts per particle,
  split into the parts along and across the contact normals (tables 3-4; F_b/cosθ ≈ 1).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.netcdf import netcdf_safe
from analysis.core.variables import describe
from analysis.fields.block_average import block_mean_and_stderr, jackknife
from analysis.fields.msd import diffusivity_from_msd, diffusivity_in_strain_window

LIGHT, HEAVY = 0, 1



class FluctuationAccumulator:
    """Per-bin, per-species moments of the velocity for the granular temperature.

    For each block, bin and species it accumulates n, Σy', Σy'², Σv_c, Σv_c², Σv_c y'
    (y' = y - bin centre, c = x, y, z).  The mean-velocity profile inside a bin is the least
    squares line v_c = a_c + b_c y' through all species together; the fluctuation of species
    s is its mean square residual about that line summed over c.
    """

    def __init__(self, bin_edges, n_blocks: int, n_species: int = 2):
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.centres = 0.5 * (self.bin_edges[1:] + self.bin_edges[:-1])
        self.n_bins = len(self.centres)
        self.n_species = n_species
        # moments: 0 n, 1 Σy', 2 Σy'², then per component c: Σv, Σv², Σv y'
        self.moments = np.zeros((n_blocks, n_species, 3 + 9, self.n_bins))

    def add_sample(self, y, velocity, species, block: int) -> None:
        y = np.asarray(y, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        species = np.asarray(species, dtype=int)
        index = np.digitize(y, self.bin_edges) - 1
        keep = (index >= 0) & (index < self.n_bins)
        index, species, y, velocity = index[keep], species[keep], y[keep], velocity[keep]
        offset = y - self.centres[index]
        flat = species * self.n_bins + index
        size = self.n_species * self.n_bins
        columns = [np.ones_like(offset), offset, offset**2]
        for c in range(3):
            v = velocity[:, c]
            columns += [v, v**2, v * offset]
        for m, weights in enumerate(columns):
            self.moments[block, :, m, :] += np.bincount(
                flat, weights=weights, minlength=size).reshape(self.n_species, self.n_bins)

    def mean_square_fluctuation(self):
        """(n_blocks, n_species, n_bins) mean square fluctuation speed, and counts."""
        m = self.moments
        pooled = m.sum(axis=1)  # (blocks, moments, bins)
        n, sy, syy = pooled[:, 0], pooled[:, 1], pooled[:, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            y_mean = sy / n
            y_var = syy / n - y_mean**2
            total = np.zeros_like(m[:, :, 0, :])
            for c in range(3):
                sv, svy = pooled[:, 3 + 3 * c], pooled[:, 5 + 3 * c]
                v_mean = sv / n
                cov = svy / n - v_mean * y_mean
                slope = np.where(y_var > 1e-12, cov / np.where(y_var > 1e-12, y_var, 1.0), 0.0)
                intercept = v_mean - slope * y_mean
                a, b = intercept[:, None, :], slope[:, None, :]
                ns, sys_, syys = m[:, :, 0], m[:, :, 1], m[:, :, 2]
                svs, svvs, svys = m[:, :, 3 + 3 * c], m[:, :, 4 + 3 * c], m[:, :, 5 + 3 * c]
                # Σ (v - a - b y')² expanded in the accumulated moments
                total += (svvs - 2 * a * svs - 2 * b * svys + a**2 * ns
                          + 2 * a * b * sys_ + b**2 * syys)
            counts = m[:, :, 0]
            mean_square = np.where(counts > 0, total / np.maximum(counts, 1), np.nan)
        return mean_square, counts


class ContactForceAccumulator:
    """Per-block, per-bin sums of the y contact force on particles (normal, tangential)."""

    def __init__(self, bin_edges, n_blocks: int):
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.n_bins = len(self.bin_edges) - 1
        self.sums = np.zeros((n_blocks, 2, self.n_bins))
        self.counts = np.zeros((n_blocks, self.n_bins))

    def add_sample(self, y, force_y_normal, force_y_tangential, block: int) -> None:
        index = np.digitize(np.asarray(y, dtype=float), self.bin_edges) - 1
        keep = (index >= 0) & (index < self.n_bins)
        index = index[keep]
        self.sums[block, 0] += np.bincount(index, weights=np.asarray(force_y_normal)[keep],
                                           minlength=self.n_bins)
        self.sums[block, 1] += np.bincount(index, weights=np.asarray(force_y_tangential)[keep],
                                           minlength=self.n_bins)
        self.counts[block] += np.bincount(index, minlength=self.n_bins)

    def block_means(self):
        with np.errstate(invalid="ignore", divide="ignore"):
            means = np.where(self.counts[:, None] > 0,
                             self.sums / np.maximum(self.counts[:, None], 1), np.nan)
        return means[:, 0], means[:, 1]


def _shear_rate(velocity_x, y):
    return np.gradient(velocity_x, y, axis=-1)


#: CF cell methods of a block-averaged bin field (bins are cells in y; a block-average
#: standard error is no CF method, so the ``_stderr`` variables carry none)
CELL_METHODS = "time: mean y: mean"


def _variable(ds, name, values, stderr, dims=("y",)):
    """A field and its block-average standard error (metadata from the catalogue)."""
    ds[name] = (dims, np.asarray(values, dtype=float), {
        "ancillary_variables": f"{name}_stderr", "cell_methods": CELL_METHODS})
    ds[f"{name}_stderr"] = (dims, np.asarray(stderr, dtype=float))


def build_fields(bin_edges, bin_volume: float, mass_ratio: float, blocks: dict,
                 lag_times=None, msd_fit_start: float = 0.5, attrs: dict | None = None,
                 block_duration: float | None = None, store_blocks: bool = False,
                 msd_strain_window=None) -> xr.Dataset:
    """Assemble the fields Dataset from per-block, per-bin block means.

    ``blocks`` holds arrays with the block index first:
    ``number_density`` (all/heavy/light under keys ``number_density``,
    ``number_density_heavy``, ``number_density_light``), ``velocity_x`` (+ ``_heavy``,
    ``_light``), ``stress_sum`` (B, 4, n: Σ S_xx, S_yy, S_zz, S_xy per bin), optional
    ``fluctuation_sq`` (B, 2, n; light, heavy), ``msd`` (B, 2, n_lags, n), and
    ``contact_force_y_normal`` / ``_tangential`` (B, n).  With ``store_blocks`` these block
    means are kept in the Dataset as ``block_<key>`` so that :func:`rebuild_fields` can
    re-average any subset of blocks (error against run time).

    D is fitted over the lags τ ≥ ``msd_fit_start`` or, with ``msd_strain_window`` = (min,
    max), per bin over the lags of strain min ≤ γ̇τ ≤ max, γ̇ the bin's mean shear rate over
    the blocks given (:func:`analysis.fields.msd.diffusivity_in_strain_window`).
    """
    edges = np.asarray(bin_edges, dtype=float)
    y = 0.5 * (edges[1:] + edges[:-1])
    ds = xr.Dataset(coords={"y": ("y", y, {"axis": "Y", "bounds": "y_bounds"})})
    ds["y_bounds"] = (("y", "nv"), np.stack([edges[:-1], edges[1:]], axis=1))
    n_all = np.asarray(blocks["number_density"], dtype=float)
    occupied = np.all(n_all > 0, axis=0)
    nan_empty = np.where(occupied, 1.0, np.nan)

    mean, err = block_mean_and_stderr(n_all * PARTICLE_VOLUME)
    _variable(ds, "packing_fraction", mean * nan_empty, err * nan_empty)
    mean, err = block_mean_and_stderr(n_all)
    _variable(ds, "number_density", mean * nan_empty, err * nan_empty)
    f, f_err = jackknife(lambda nh, nl: nh / (nh + nl),
                         {"nh": blocks["number_density_heavy"], "nl": blocks["number_density_light"]})
    _variable(ds, "heavy_fraction", f * nan_empty, f_err * nan_empty)
    for suffix in ("", "_heavy", "_light"):
        values = np.asarray(blocks[f"velocity_x{suffix}"], dtype=float)
        dens = np.asarray(blocks[f"number_density{suffix}" if suffix else "number_density"])
        values = np.where(dens > 0, values, np.nan)
        mean, err = block_mean_and_stderr(values)
        _variable(ds, f"velocity_x{suffix}", mean * nan_empty, err * nan_empty)

    stress = np.asarray(blocks["stress_sum"], dtype=float) / bin_volume
    mean, err = block_mean_and_stderr(-stress[:, 3])
    _variable(ds, "shear_stress", mean * nan_empty, err * nan_empty)
    mean, err = block_mean_and_stderr(stress[:, 1])
    _variable(ds, "normal_stress_yy", mean * nan_empty, err * nan_empty)
    mean, err = block_mean_and_stderr(-(stress[:, 0] + stress[:, 1] + stress[:, 2]) / 3.0)
    _variable(ds, "pressure", mean * nan_empty, err * nan_empty)

    velocity = np.asarray(blocks["velocity_x"], dtype=float)
    rate_blocks = _shear_rate(velocity, y)
    mean, err = block_mean_and_stderr(rate_blocks)
    _variable(ds, "shear_rate", mean * nan_empty, err * nan_empty)
    def viscosity(s, v):
        rate = _shear_rate(v, y)
        return np.where(rate > 0, np.abs(s) / np.where(rate > 0, rate, 1.0), np.nan)

    # η is defined where the layer shears (γ̇ > 0); NaN elsewhere (e.g. the surface bin)
    eta, eta_err = jackknife(viscosity, {"s": -stress[:, 3], "v": velocity})
    _variable(ds, "viscosity", eta * nan_empty, eta_err * nan_empty)

    if "fluctuation_sq" in blocks:
        fluct = np.asarray(blocks["fluctuation_sq"], dtype=float)
        for species, name in ((HEAVY, "heavy"), (LIGHT, "light")):
            mean, err = block_mean_and_stderr(fluct[:, species])
            _variable(ds, f"fluctuation_velocity_sq_{name}", mean * nan_empty, err * nan_empty)

        def temperature(nh, nl, uh, ul):
            frac = nh / (nh + nl)
            return 0.5 * (np.nan_to_num(frac * mass_ratio * uh)
                          + np.nan_to_num((1.0 - frac) * ul))

        t_k, t_err = jackknife(temperature, {
            "nh": blocks["number_density_heavy"], "nl": blocks["number_density_light"],
            "uh": np.nan_to_num(fluct[:, HEAVY]), "ul": np.nan_to_num(fluct[:, LIGHT])})
        _variable(ds, "granular_temperature", t_k * nan_empty, t_err * nan_empty)

    if "msd" in blocks and lag_times is not None:
        msd = np.asarray(blocks["msd"], dtype=float)  # (B, 2, L, n)
        lag_times = np.asarray(lag_times, dtype=float)
        ds = ds.assign_coords(lag_time=("lag_time", lag_times))
        if msd_strain_window is None:
            diff = diffusivity_from_msd(lag_times, msd, msd_fit_start)  # (B, 2, n)
        else:
            diff = diffusivity_in_strain_window(lag_times, msd, ds["shear_rate"].values,
                                                *(float(v) for v in msd_strain_window))
        for species, name in ((HEAVY, "heavy"), (LIGHT, "light")):
            mean, err = block_mean_and_stderr(diff[:, species])
            _variable(ds, f"diffusivity_{name}", mean * nan_empty, err * nan_empty)
            m_mean, m_err = block_mean_and_stderr(msd[:, species])
            ds[f"mean_square_displacement_{name}"] = (("lag_time", "y"), m_mean, {
                "ancillary_variables": f"mean_square_displacement_{name}_stderr"})
            ds[f"mean_square_displacement_{name}_stderr"] = (("lag_time", "y"), m_err)
        ds.attrs["msd_fit_start"] = float(msd_fit_start)

    if "contact_force_y_normal" in blocks:
        normal = np.asarray(blocks["contact_force_y_normal"], dtype=float)
        tangential = np.asarray(blocks["contact_force_y_tangential"], dtype=float)
        for name, values in (("contact_force_y", normal + tangential),
                             ("contact_force_y_normal", normal),
                             ("contact_force_y_tangential", tangential)):
            mean, err = block_mean_and_stderr(values)
            _variable(ds, name, mean * nan_empty, err * nan_empty)

    if store_blocks:
        _store_blocks(ds, blocks)
    ds.attrs.update({"Conventions": "CF-1.8", "n_blocks": int(n_all.shape[0]),
                     "bin_width": float(edges[1] - edges[0]), "bin_volume": float(bin_volume),
                     "mass_ratio": float(mass_ratio)})
    if block_duration is not None:
        ds.attrs["block_duration"] = float(block_duration)
    if attrs:
        ds.attrs.update(netcdf_safe(attrs))
    if msd_strain_window is None:  # the window D was fitted over (not one inherited in attrs)
        ds.attrs.pop("msd_strain_window", None)
    elif "msd" in blocks and lag_times is not None:
        ds.attrs["msd_strain_window"] = np.array([float(v) for v in msd_strain_window])
    return describe(ds)


BLOCK_DIMS = {
    "stress_sum": ("block", "stress_component", "y"),
    "fluctuation_sq": ("block", "species", "y"),
    "msd": ("block", "species", "lag_time", "y"),
}
#: per-block means that a fields file stores as ``block_<key>`` (fields.nc)
BLOCK_KEYS = ("number_density", "number_density_heavy", "number_density_light", "velocity_x",
              "velocity_x_heavy", "velocity_x_light", "stress_sum", "fluctuation_sq", "msd",
              "contact_force_y_normal", "contact_force_y_tangential")


def _store_blocks(ds: xr.Dataset, blocks: dict) -> None:
    ds.coords["stress_component"] = ("stress_component", ["xx", "yy", "zz", "xy"])
    ds.coords["species"] = ("species", ["light", "heavy"])
    for key, values in blocks.items():
        if key not in BLOCK_KEYS:
            continue
        dims = BLOCK_DIMS.get(key, ("block", "y"))
        if key == "msd" and "lag_time" not in ds.coords:
            continue
        ds[f"block_{key}"] = (dims, np.asarray(values, dtype=float))


def rebuild_fields(ds: xr.Dataset, blocks=None) -> xr.Dataset:
    """Fields from the stored block means of ``ds`` (all blocks or the ones selected).

    ``blocks`` is anything ``isel(block=...)`` takes, e.g. ``slice(0, 4)`` for the first
    four blocks of the production window.
    """
    if "block_number_density" not in ds:
        raise ValueError("this fields file stores no block means (written without store_blocks)")
    selection = ds if blocks is None else ds.isel(block=blocks)
    data = {name[len("block_"):]: selection[name].values for name in selection.data_vars
            if name.startswith("block_") and name[len("block_"):] in BLOCK_KEYS}
    edges = np.append(ds["y_bounds"].values[:, 0], ds["y_bounds"].values[-1, 1])
    lag_times = ds["lag_time"].values if "lag_time" in ds.coords else None
    return build_fields(edges, ds.attrs["bin_volume"], ds.attrs["mass_ratio"], data,
                        lag_times=lag_times, msd_fit_start=ds.attrs.get("msd_fit_start", 0.5),
                        attrs=dict(ds.attrs), block_duration=ds.attrs.get("block_duration"),
                        msd_strain_window=ds.attrs.get("msd_strain_window"))


#: the variables a strain window of the MSD fit changes
DIFFUSIVITY_VARIABLES = ("diffusivity_heavy", "diffusivity_heavy_stderr", "diffusivity_light",
                         "diffusivity_light_stderr")


def with_msd_strain_window(ds: xr.Dataset, window) -> xr.Dataset:
    """``ds`` with D_H, D_L refitted from its stored block MSD over a strain window
    (min, max) of γ̇τ per bin (``window`` None: ``ds`` unchanged).  Every other variable and
    attribute stays; ``msd_strain_window`` records the window, so block subsets rebuilt
    from ``ds`` (jackknife replicates, run-time prefixes) use it too.  Files without block
    MSD (tracer runs, other studies' outputs) are returned unchanged."""
    if window is None or "block_msd" not in ds or "lag_time" not in ds.coords:
        return ds
    refitted = rebuild_fields(ds.assign_attrs(msd_strain_window=np.array([float(v) for v in window])))
    out = ds.copy()
    for name in DIFFUSIVITY_VARIABLES:
        out[name] = refitted[name]
    out.attrs["msd_strain_window"] = refitted.attrs["msd_strain_window"]
    return out


def trim_empty_bins(ds: xr.Dataset) -> xr.Dataset:
    """Drop bins above the highest occupied one (the free surface region stays)."""
    occupied = np.flatnonzero(np.isfinite(ds["packing_fraction"].values))
    if occupied.size == 0:
        return ds
    return ds.isel(y=slice(0, occupied[-1] + 1))
