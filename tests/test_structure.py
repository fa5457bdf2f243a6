"""The DEM package's structure: LAMMPS fragments as package data, and the pure parts of the
layer construction and the tracer protocol (no LAMMPS needed)."""

import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from conftest import PROJECT

from analysis.dem.case import ChuteCase, Protocol, TracerSetup
from analysis.dem.fragments import fragment_names, fragment_text, render
from analysis.dem.layer import LATTICE_SPACING, heavy_count, initial_order, lattice_sites
from analysis.dem.tracers import SLAB_HALF_THICKNESS, select_tracers

PLACEHOLDER = re.compile(r"\$\{(\w+)\}")


def placeholders(name: str) -> set[str]:
    return set(PLACEHOLDER.findall(fragment_text(name)))


def test_every_fragment_renders_with_its_placeholders_and_refuses_a_missing_one():
    names = fragment_names()
    assert {"chute_box", "contact_model", "gravity", "equilibration_averaging",
            "particle_properties", "tracer_mass"} <= set(names)
    for name in names:
        needed = placeholders(name)
        text = render(name, **{k: 1.5 for k in needed})
        assert "${" not in text, name
        assert text.lstrip().startswith("#"), f"{name}.lmp has no comment saying what it does"
        if needed:
            with pytest.raises(KeyError, match=sorted(needed)[0]):
                render(name, **{k: 1 for k in sorted(needed)[1:]})


def test_floats_reach_lammps_exactly():
    """Gravity's components are written with every digit (repr), so a rendered input and
    the driver's arithmetic agree to the last bit."""
    g = np.sin(np.radians(25.0))
    text = render("gravity", g_x=float(g), g_y=np.float64(-np.cos(np.radians(25.0))))
    value = float(re.search(r"vector (\S+)", text).group(1))
    assert value == g
    assert "np.float64" not in text


def test_a_wheel_holds_the_fragments_and_a_non_editable_install_finds_them(tmp_path):
    """Built as a wheel (not editable) and imported from there, the package still finds
    every fragment: the repository's top-level lammps_inputs/ is installed as the package
    data analysis.lammps_inputs, not read from beside the source tree."""
    source = tmp_path / "source"  # a copy: a build leaves build/ and *.egg-info behind
    for folder in ("src", "lammps_inputs"):  # the fragments live at the top of the repo
        shutil.copytree(PROJECT / folder, source / folder,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(PROJECT / name, source / name)
    wheels = tmp_path / "wheels"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                            str(wheels), str(source)], capture_output=True, text=True,
                           cwd=tmp_path)
    assert build.returncode == 0, build.stderr[-3000:]
    wheel = next(wheels.glob("*.whl"))
    with zipfile.ZipFile(wheel) as archive:
        shipped = {n for n in archive.namelist() if n.endswith(".lmp")}
        archive.extractall(tmp_path / "site")
    assert shipped == {f"analysis/lammps_inputs/{name}.lmp" for name in fragment_names()}
    probe = ("import analysis, analysis.dem.fragments as f; print(analysis.__file__); "
             "print(len([f.render(n, **{k: 1 for k in __import__('re').findall("
             "r'\\$\\{(\\w+)\\}', f.fragment_text(n))}) for n in f.fragment_names()]))")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=tmp_path, env={"PYTHONPATH": str(tmp_path / "site"),
                                            "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr[-3000:]
    module_file, count = run.stdout.split()
    assert module_file.startswith(str(tmp_path / "site"))
    assert int(count) == len(fragment_names())


def _case(arrangement, **kw):
    return ChuteCase(name="c", study="mixture", theta_deg=25.0, height=10.0, length_x=10.0,
                     length_z=10.0, mass_ratio=3.0, heavy_fraction=0.5,
                     initial_arrangement=arrangement, protocol=Protocol(), **kw)


def test_lattice_sites_fill_rows_from_the_bottom_without_contacts():
    rng = np.random.default_rng(1)
    sites = lattice_sites(10.0, 8.0, 250, 1.1, rng)
    assert sites.shape == (250, 3)
    rows = np.unique(sites[:, 1])
    assert np.allclose(np.diff(rows), LATTICE_SPACING)
    per_row = int(10.0 // LATTICE_SPACING) * int(8.0 // LATTICE_SPACING)
    assert np.count_nonzero(sites[:, 1] == rows[0]) == per_row  # full rows below the top one
    distances = np.linalg.norm(sites[:, None, :] - sites[None, :, :], axis=-1)
    assert distances[np.triu_indices(250, 1)].min() > 1.0  # no two particles touch


@pytest.mark.parametrize("arrangement, sign", [("heavy_on_top", +1), ("heavy_on_bottom", -1)])
def test_sharp_starts_put_the_heavy_particles_at_the_top_or_the_bottom(arrangement, sign):
    rng = np.random.default_rng(2)
    heights = np.repeat(np.arange(10.0), 30)
    case = _case(arrangement)
    n_heavy = heavy_count(case, heights.size)
    assert n_heavy == 150
    order = initial_order(case, heights, n_heavy, rng)
    heavy, light = heights[order[-n_heavy:]], heights[order[:-n_heavy]]
    assert sign * (heavy.min() - light.max()) >= 0 if sign > 0 else heavy.max() <= light.min()


def test_tracers_lie_in_the_slab_and_keep_their_distance_across_the_periodic_box():
    rng = np.random.default_rng(3)
    n_base, n = 50, 3000
    positions = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 20, n),
                                 rng.uniform(0, 10, n)])
    positions[:n_base, 1] = 10.0  # base particles in the slab are never chosen
    tracer = TracerSetup(height=10.0, per_run=8, min_separation=3.0)
    chosen = select_tracers(positions, n_base, tracer, np.array([10.0, 10.0]), 8, rng)
    assert chosen.min() >= n_base and len(set(chosen)) == len(chosen) >= 4
    assert np.all(np.abs(positions[chosen, 1] - 10.0) <= SLAB_HALF_THICKNESS)
    xz = positions[chosen][:, [0, 2]]
    delta = np.abs(xz[:, None] - xz[None, :])
    delta = np.minimum(delta, 10.0 - delta)
    separation = np.hypot(delta[..., 0], delta[..., 1])[np.triu_indices(len(chosen), 1)]
    assert separation.min() >= 3.0


def test_an_output_is_written_complete_or_not_at_all(tmp_path):
    """A writer that fails leaves neither the output nor its temporary file; one that
    succeeds replaces the old output in one step; a non-committing rank leaves the file to
    the writing one."""
    from analysis.core.files import atomic_path, write_text_atomic

    target = tmp_path / "sub" / "fields.nc"
    write_text_atomic(target, "old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            assert tmp.suffix == ".nc" and tmp.parent == target.parent and tmp != target
            tmp.write_text("half")
            raise RuntimeError("killed part-way")
    assert target.read_text() == "old"
    assert sorted(p.name for p in target.parent.iterdir()) == ["fields.nc"]
    with atomic_path(target) as tmp:
        tmp.write_text("new")
        assert target.read_text() == "old"  # not visible before the block ends
    assert target.read_text() == "new"
    with atomic_path(target, commit=False, unique=False) as tmp:
        tmp.write_text("other rank")
    assert target.read_text() == "new" and tmp.exists()


def test_the_cost_line_never_prices_a_step_below_a_dense_flow():
    """A calibration whose thin layer came out cheaper per atom than the thick one (a
    negative fixed cost) prices every size at the thick run's cost per atom-step; a line
    with a positive fixed cost is used as measured."""
    from analysis.campaign.cost_estimate import cost_line, seconds_for

    runs = [{"atoms": 432, "steps": 16000, "seconds": 0.44},
            {"atoms": 1208, "steps": 16000, "seconds": 3.17}]
    slope = (3.17 - 0.44) / 16000 / (1208 - 432)
    negative = {"seconds_per_step": 0.44 / 16000 - slope * 432, "seconds_per_atom_step": slope,
                "runs": runs}
    assert negative["seconds_per_step"] < 0
    per_atom = 3.17 / (16000 * 1208)
    assert cost_line(negative) == (0.0, per_atom)
    assert seconds_for(negative, 292, 10000) == pytest.approx(292 * 10000 * per_atom)
    assert seconds_for(negative, 292, 10000) > 292 * 10000 * 0.44 / (16000 * 432)
    positive = {"seconds_per_step": 2e-5, "seconds_per_atom_step": 1.5e-7, "runs": runs}
    assert seconds_for(positive, 1000, 100) == pytest.approx(100 * (2e-5 + 1.5e-7 * 1000))


def test_a_bracket_may_start_its_under_segregated_side_nearer():
    """``bracket.shift_above`` moves only the predicted_above start; unset, it stays out of
    the case configuration (a finished case is not rerun) and both starts use ``shift``."""
    import copy

    from analysis.campaign.config import CaseSpec, case_config, load_config
    from analysis.dem.bracket import side_cases

    scene = load_config(PROJECT / "config.yaml")["scenes"]["test"]
    spec = CaseSpec("mixture", 25.0, 0.5, 3.0, 0.5)
    scene["studies"]["mixture"]["bracket"].update(starts=["predicted_below", "predicted_above"],
                                                  shift=1.0)
    plain = case_config(scene, spec)
    assert "shift_above" not in plain["bracket"]
    assert [c.profile_shift for c in side_cases(plain)] == [1.0, -1.0]
    nearer = copy.deepcopy(scene)
    nearer["studies"]["mixture"]["bracket"]["shift_above"] = 0.5
    config = case_config(nearer, spec)
    assert config["bracket"]["shift_above"] == 0.5 and config != plain
    below, above = side_cases(config)
    assert (below.profile_shift, above.profile_shift) == (1.0, -0.5)


def test_the_heavy_on_bottom_flowing_start_gives_the_lowest_particles_the_heavy_mass():
    """The upper start of a bracket: complete segregation of the spun-up light layer."""
    from analysis.dem.layer import flowing_order

    case = _case("heavy_on_bottom_flowing")
    heights = np.random.default_rng(2).uniform(0.0, 10.0, 200)
    order = flowing_order(case, heights, 60, np.random.default_rng(0))
    heavy = order[-60:]
    assert np.max(heights[heavy]) < np.min(np.delete(heights, heavy))
    assert case.flowing_start
