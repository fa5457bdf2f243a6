"""The final configuration of each mixture (issue 35): extended XYZ for OVITO, the fields
file's layer_* variables and the side view of the report."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from analysis.core.extxyz import PROPERTIES, ExtxyzError, Frame, read_extxyz, write_extxyz
from analysis.fields import snapshot
from analysis.report.figures.layers import draw_layers


def random_frame(rng, n=40, start="targeted_over") -> Frame:
    low, high = np.array([0.0, -1.2, 0.0]), np.array([8.0, 30.0, 8.0])
    return Frame(species=rng.choice(["light", "heavy", "base"], n),
                 position=rng.uniform(low, high, (n, 3)), velocity=rng.normal(0, 1, (n, 3)),
                 radius=np.full(n, 0.5), ids=np.arange(1, n + 1), box_low=low, box_high=high,
                 time=850.0, info={"case": "theta26_mH3_fT0.5", "start": start})


def captures(rng, n=30, starts=2):
    types = np.r_[np.full(10, 3), np.full(10, 1), np.full(10, 2)]
    return [{"ids": np.arange(1, n + 1), "type": types, "position": rng.uniform(0, 8, (n, 3)),
             "velocity": rng.normal(0, 1, (n, 3)), "radius": np.full(n, 0.5),
             "time": 100.0 + k, "box_low": np.zeros(3), "box_high": np.full(3, 8.0)}
            for k in range(starts)]


def test_extxyz_round_trip_keeps_every_column_and_the_box(tmp_path):
    rng = np.random.default_rng(1)
    written = [random_frame(rng), random_frame(rng, start="targeted_under")]
    write_extxyz(tmp_path / "layer.xyz", written)
    header = (tmp_path / "layer.xyz").read_text().splitlines()[1]
    # what OVITO reads: the cell, its origin, the periodic directions and the columns
    assert 'Lattice="8 0 0 0 31.2 0 0 0 8"' in header and 'Origin="0 -1.2 0"' in header
    assert 'pbc="T F T"' in header and f"Properties={PROPERTIES}" in header
    read = read_extxyz(tmp_path / "layer.xyz")
    assert len(read) == 2
    for a, b in zip(written, read):
        assert list(a.species) == list(b.species) and np.array_equal(a.ids, b.ids)
        np.testing.assert_allclose(b.position, a.position, atol=5e-6)
        np.testing.assert_allclose(b.velocity, a.velocity, atol=5e-6)
        np.testing.assert_allclose(b.radius, a.radius)
        np.testing.assert_allclose(b.box_high, a.box_high)
        assert b.time == a.time and b.info == a.info


def test_extxyz_refuses_what_it_cannot_read_or_write(tmp_path):
    rng = np.random.default_rng(2)
    path = tmp_path / "layer.xyz"
    write_extxyz(path, [random_frame(rng)])
    lines = path.read_text().splitlines()
    (tmp_path / "short.xyz").write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(ExtxyzError, match="announces 40 particles"):
        read_extxyz(tmp_path / "short.xyz")
    (tmp_path / "other.xyz").write_text("\n".join([lines[0], lines[1].replace(
        "radius:R:1:", "")] + lines[2:]) + "\n")
    with pytest.raises(ExtxyzError, match="Properties"):
        read_extxyz(tmp_path / "other.xyz")
    bad = random_frame(rng)
    bad.species[0] = "a b"
    with pytest.raises(ExtxyzError, match="blanks"):
        write_extxyz(tmp_path / "bad.xyz", [bad])
    assert not (tmp_path / "bad.xyz").exists()  # nothing partial left behind
    with pytest.raises(ExtxyzError, match="shape"):
        Frame(species=np.array(["light"]), position=np.zeros((2, 3)), velocity=np.zeros((1, 3)),
              radius=np.ones(1), ids=np.ones(1), box_low=np.zeros(3), box_high=np.ones(3))


def test_snapshot_variables_give_back_the_frames_and_refuse_mismatched_starts():
    rng = np.random.default_rng(3)
    caught = captures(rng)
    ds = snapshot.snapshot_dataset(caught, ["targeted_over", "targeted_under"])
    ds.attrs.update(case="c", theta_deg=26.0, mass_ratio=3.0, heavy_fraction_total=0.5)
    assert snapshot.has_snapshot(ds)
    out = snapshot.frames(ds)
    assert [f.info["start"] for f in out] == ["targeted_over", "targeted_under"]
    assert [f.time for f in out] == [100.0, 101.0]
    assert list(out[1].species[:10]) == ["base"] * 10 and list(out[1].species[-10:]) == ["heavy"] * 10
    np.testing.assert_allclose(out[0].position, caught[0]["position"], rtol=1e-6)
    # Δy of a configuration whose heavy particles all lie 2 d below its light ones
    f = out[0]
    f.position[f.species == "light", 1] = 5.0
    f.position[f.species == "heavy", 1] = 3.0
    assert snapshot.separation(f) == pytest.approx(2.0)
    other = captures(rng)
    other[1]["ids"] = other[1]["ids"][::-1]
    with pytest.raises(ValueError, match="atom IDs differ"):
        snapshot.snapshot_dataset(other, ["a", "b"])
    other = captures(rng)
    other[0]["type"] = other[0]["type"] + 3
    with pytest.raises(ValueError, match="atom types"):
        snapshot.snapshot_dataset(other, ["a", "b"])
    with pytest.raises(ValueError, match="no final configuration"):
        snapshot.frames(xr.Dataset(attrs={"case": "old"}))


def test_layer_files_and_picture_mark_a_mixture_without_snapshot(tmp_path):
    rng = np.random.default_rng(4)
    new = snapshot.snapshot_dataset(captures(rng), ["targeted_over", "targeted_under"])
    new.attrs["case"] = "theta26_mH3_fT0.5"
    cases = {"theta26_mH3_fT0.5": new, "theta25_mH3_fT0.5": xr.Dataset(attrs={"case": "old"})}
    states = snapshot.write_layer_files(cases, tmp_path / "layers")
    assert sorted(p.name for p in (tmp_path / "layers").iterdir()) == [
        "README.md", "theta26_mH3_fT0.5.xyz"]
    assert "not available" in states["theta25_mH3_fT0.5"]
    index = (tmp_path / "layers" / "README.md").read_text()
    assert "| theta25_mH3_fT0.5 | not available" in index
    assert len(read_extxyz(tmp_path / "layers" / "theta26_mH3_fT0.5.xyz")) == 2
    draw_layers(cases, tmp_path / "layers.png")
    assert (tmp_path / "layers.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_test_scene_mixture_ends_with_a_picture_of_each_start(test_scene_workdir):
    results = test_scene_workdir / "results/test"
    with xr.open_dataset(results / "mixture/theta25_mH3_fT0.5/fields.nc") as ds:
        ds = ds.load()
    layer = snapshot.frames(ds)
    assert [f.info["start"] for f in layer] == list(ds["start"].values)
    assert layer[0].time == pytest.approx(ds.attrs["simulated_time"])
    for frame, start in zip(layer, ds["start"].values):
        # the configured inventory of every start
        for species, key in (("light", "inventory_light_particles"),
                             ("heavy", "inventory_heavy_particles"),
                             ("base", "inventory_base_particles")):
            assert (frame.species == species).sum() == ds.attrs[f"{key}_{start}"]
        base, flowing = frame.species == "base", frame.species != "base"
        assert np.all(frame.velocity[base] == 0)  # the base is frozen
        assert frame.velocity[flowing, 0].mean() > 0.1  # the layer flows down the slope (+x)
        assert np.all((frame.position >= frame.box_low - 1e-9)
                      & (frame.position <= frame.box_high + 1e-9))
        # the snapshot's Δy near the mean of the start's last segment (instantaneous: ±1 d)
        history = ds["bracket_separation"].sel(start=start).values
        assert abs(snapshot.separation(frame) - history[np.isfinite(history)][-1]) < 1.0
    # the OVITO file holds the same configuration, and the report draws it
    read = read_extxyz(results / "layers/theta25_mH3_fT0.5.xyz")
    assert len(read) == 2
    np.testing.assert_allclose(read[1].position, layer[1].position, atol=1e-5)
    assert (results / "figures/mixture_layers.png").stat().st_size > 10_000
