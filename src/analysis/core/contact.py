"""Contact model of §2: the L3 linear spring-dashpot model of Silbert et al. (2001).

Normal force (Hooke with a viscous dashpot) and a linear tangential spring with history,
truncated at the Coulomb limit |F_t| <= μp |F_n|; no tangential damping (e_t = 1):

    F_n = k_n δ n - γ_n m_eff v_n,        F_t = -k_t Δs_t  (|F_t| <= μp |F_n|)

For a binary collision of reduced mass m_eff = m_i m_j / (m_i + m_j) the normal equation is a
damped harmonic oscillator.  With the damping chosen so that the coefficient of restitution is
e_n *for every pair* (LAMMPS ``damping coeff_restitution``), the collision (contact) time is

    t_c = π / sqrt(k_n/m_eff - γ²/4) = sqrt(m_eff/k_n) * sqrt(π² + ln² e_n),

largest for the heaviest pair and smallest for the lightest.  The time step is a fraction of
the smallest t_c (the paper: dt ≈ t_c/50 for two light particles; with k_n = 2e5 m_L g/d and
e_n = 0.88, t_c ≈ 4.97e-3 (d/g)^½ and dt ≈ 9.9e-5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Volume of a particle of diameter d = 1.
PARTICLE_VOLUME = math.pi / 6.0


def reduced_mass(mass_i: float, mass_j: float) -> float:
    """m_i m_j / (m_i + m_j); an infinite mass (frozen base) gives the other mass."""
    if math.isinf(mass_i):
        return mass_j
    if math.isinf(mass_j):
        return mass_i
    return mass_i * mass_j / (mass_i + mass_j)


def collision_time(normal_stiffness: float, restitution: float, effective_mass: float) -> float:
    """Duration of a binary linear spring-dashpot collision, t_c = sqrt(m/k) sqrt(π² + ln² e).

    >>> round(collision_time(2e5, 0.88, 0.5), 6)
    0.004971
    """
    if normal_stiffness <= 0:
        raise ValueError(f"normal_stiffness must be > 0, got {normal_stiffness}")
    if not 0 < restitution <= 1:
        raise ValueError(f"restitution must be in (0, 1], got {restitution}")
    if effective_mass <= 0:
        raise ValueError(f"effective_mass must be > 0, got {effective_mass}")
    return math.sqrt(effective_mass / normal_stiffness) * math.sqrt(
        math.pi**2 + math.log(restitution) ** 2
    )


def maximum_overlap(normal_stiffness: float, restitution: float, effective_mass: float,
                    impact_speed: float) -> float:
    """Peak overlap of a damped linear collision at normal impact speed v0.

    Solving m x'' + c x' + k x = 0 with x(0) = 0, x'(0) = v0: x(t) = v0/ω e^{-βω0 t} sin(ω t)
    with ω0 = sqrt(k/m), ω = ω0 sqrt(1-β²); the peak is at tan(ω t*) = ω/(β ω0).
    """
    t_c = collision_time(normal_stiffness, restitution, effective_mass)
    omega = math.pi / t_c
    damping_rate = -math.log(restitution) / t_c  # = β ω0
    t_peak = math.atan2(omega, damping_rate) / omega
    return impact_speed / omega * math.exp(-damping_rate * t_peak) * math.sin(omega * t_peak)


@dataclass(frozen=True)
class ContactModel:
    """Parameters of the L3 contact model in units of m_L, d, g.

    Attributes
    ----------
    normal_stiffness : k_n in m_L g / d (paper: 2e5)
    restitution : e_n for every pair of particle types (paper: 0.88)
    friction : μp, the Coulomb coefficient (paper: 0.5)
    tangential_stiffness_ratio : k_t / k_n (paper: 2/7)
    timestep_fraction : dt / t_c of the lightest pair (paper: 1/50)
    """

    normal_stiffness: float = 2.0e5
    restitution: float = 0.88
    friction: float = 0.5
    tangential_stiffness_ratio: float = 2.0 / 7.0
    timestep_fraction: float = 1.0 / 50.0

    @property
    def tangential_stiffness(self) -> float:
        return self.tangential_stiffness_ratio * self.normal_stiffness

    def collision_time(self, mass_i: float = 1.0, mass_j: float = 1.0) -> float:
        return collision_time(self.normal_stiffness, self.restitution,
                              reduced_mass(mass_i, mass_j))

    def lightest_pair_collision_time(self, masses) -> float:
        """t_c of the pair of flowing particles with the smallest reduced mass."""
        lightest = min(masses)
        return self.collision_time(lightest, lightest)

    def timestep(self, masses=(1.0,)) -> float:
        """dt = timestep_fraction * t_c(lightest pair)."""
        return self.timestep_fraction * self.lightest_pair_collision_time(masses)

    def lammps_variables(self) -> dict[str, float]:
        """Values substituted into ``lammps_inputs/contact_model.lmp``."""
        return {
            "kn": self.normal_stiffness,
            "kt": self.tangential_stiffness,
            "en": self.restitution,
            "mu": self.friction,
        }
