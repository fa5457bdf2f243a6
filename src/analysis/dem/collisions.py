"""Two-sphere checks of the contact model in LAMMPS (``lammps_inputs/two_sphere.lmp``).

* :func:`head_on_collision` - normal restitution e_n = -v'_n / v_n, contact time and peak
  overlap of a head-on collision of two spheres of masses m_1, m_2 (a frozen partner stands
  for the base: infinite mass).
* :func:`sliding_contact` - a sphere pressed onto a frozen sphere by a constant load while
  moving tangentially; returns |F_t| / F_n sampled during the contact, which must equal the
  Coulomb coefficient μp once the tangential spring has yielded.
"""

from __future__ import annotations

import numpy as np

from analysis.core.contact import ContactModel
from analysis.dem.extract import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY
from analysis.dem.fragments import render
from analysis.dem.lammps_loader import new_lammps


def _two_sphere_lammps(model: ContactModel, mass_1, mass_2, x1, y1, x2, y2, frozen_2):
    lmp = new_lammps()
    mass_2_value = 1.0 if np.isinf(mass_2) else mass_2
    lmp.commands_string(render("two_sphere", mass_1=float(mass_1), mass_2=float(mass_2_value),
                               x1=x1, y1=y1, x2=x2, y2=y2))
    lmp.commands_string(render("contact_model", **model.lammps_variables()))
    lmp.command("neighbor 0.2 bin")
    lmp.command("neigh_modify delay 0 every 1 check yes")
    if frozen_2 or np.isinf(mass_2):
        lmp.command("group moving id 1")
        lmp.command("group frozen id 2")
        lmp.command("fix freeze frozen freeze")
        lmp.command("fix integrate moving nve/sphere")
    else:
        lmp.command("fix integrate all nve/sphere")
    lmp.command("compute contacts all pair/local dist force p1 p2 p3 p4 cutoff radius")
    return lmp


def head_on_collision(model: ContactModel | None = None, mass_1: float = 1.0,
                      mass_2: float = 1.0, impact_speed: float = 1.0,
                      timestep: float | None = None) -> dict:
    """Run one head-on collision along x and measure what the contact model produces.

    Returns a dict with ``restitution`` (-(relative normal velocity after)/(before)),
    ``contact_time`` (first to last step with overlap, in (d/g)^½), ``max_overlap`` (d),
    ``predicted_contact_time`` (analytic t_c) and ``timestep``.
    """
    model = model or ContactModel()
    t_c = model.collision_time(mass_1, mass_2)
    dt = timestep if timestep is not None else model.timestep_fraction * t_c
    gap = 0.5 * impact_speed * dt  # start just apart so the contact begins in the first step
    lmp = _two_sphere_lammps(model, mass_1, mass_2, -0.5 - gap, 0.0, 0.5 + gap, 0.0,
                             frozen_2=np.isinf(mass_2))
    try:
        lmp.command(f"timestep {dt!r}")
        if np.isinf(mass_2):
            lmp.command(f"velocity moving set {impact_speed!r} 0 0")
        else:
            total = mass_1 + mass_2
            # centre-of-mass frame: relative speed = impact_speed
            lmp.command(f"set atom 1 vx {impact_speed * mass_2 / total!r}")
            lmp.command(f"set atom 2 vx {-impact_speed * mass_1 / total!r}")
        lmp.command("run 0")
        n_steps = int(np.ceil(3.0 * t_c / dt)) + 10
        overlaps = np.zeros(n_steps)
        for step in range(n_steps):
            lmp.command("run 1 pre no post no")
            x = lmp.numpy.extract_atom("x")[:2]
            overlaps[step] = max(0.0, 1.0 - float(np.linalg.norm(x[0] - x[1])))
        v = lmp.numpy.extract_atom("v")[:2].copy()
        in_contact = np.flatnonzero(overlaps > 0)
        contact_steps = (in_contact[-1] - in_contact[0] + 1) if in_contact.size else 0
        relative_after = v[1, 0] - v[0, 0]
        return {
            "restitution": float(relative_after / impact_speed),
            "contact_time": float(contact_steps * dt),
            "max_overlap": float(overlaps.max()),
            "predicted_contact_time": float(t_c),
            "timestep": float(dt),
        }
    finally:
        lmp.close()


def sliding_contact(model: ContactModel | None = None, normal_load: float = 20.0,
                    tangential_speed: float = 1.0, duration: float = 0.05) -> dict:
    """Press sphere 1 onto frozen sphere 2 with ``normal_load`` while it slides at speed u.

    Rotation of sphere 1 is prevented (its angular velocity is zeroed each step) so the
    contact keeps sliding; the tangential spring saturates at μp F_n after a displacement
    μp F_n / k_t.  Returns the sampled ratio |F_t| / F_n and the normal force.
    """
    model = model or ContactModel()
    dt = model.timestep()
    static_overlap = normal_load / model.normal_stiffness
    lmp = _two_sphere_lammps(model, 1.0, np.inf, 0.0, 1.0 - static_overlap, 0.0, 0.0,
                             frozen_2=True)
    try:
        lmp.command(f"timestep {dt!r}")
        lmp.command(f"fix load moving addforce 0.0 {-normal_load!r} 0.0")
        lmp.command(f"velocity moving set {tangential_speed!r} 0 0")
        lmp.command("run 0")
        n_steps = int(duration / dt)
        ratios, normal = [], []
        for _ in range(n_steps):
            lmp.command("set atom 1 omega 0.0 0.0 0.0")
            lmp.command("run 1 pre no post no")
            rows = lmp.numpy.extract_compute("contacts", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
            if rows is None or len(rows) == 0:
                continue
            row = np.atleast_2d(rows)[0]
            force_normal, force_tangential = row[1], row[5]
            if force_normal > 0:
                ratios.append(force_tangential / force_normal)
                normal.append(force_normal)
        ratios = np.asarray(ratios)
        return {
            "friction_ratio": ratios,
            "normal_force": np.asarray(normal),
            "steps": n_steps,
            "timestep": dt,
        }
    finally:
        lmp.close()
