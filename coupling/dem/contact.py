"""The linear spring-dashpot contact with a Coulomb limit: stiffness, damping and contact times of one pair.

A contact of the linear law pushes with ``F = k_n delta + gamma_n d(delta)/dt``
along the line of centres while the bodies overlap by ``delta``, and never
pulls: the force is set to zero where that sum turns negative (LIGGGHTS'
``limitForce on``), so the bodies part with no attraction at the end of a
contact.  Tangentially a spring ``k_t = ratio k_n`` is cut at the Coulomb limit
``mu F``, with no tangential dashpot, as in YADE's
``Law2_ScGeom_FrictPhys_CundallStrack``.

Stiffness: YADE's ``Ip2_FrictMat_FrictMat_FrictPhys`` rule from Young's
moduli and radii, ``k_n = 2 E1 R1 E2 R2 / (E1 R1 + E2 R2)`` (``E R`` for two
equal spheres), where a plane (the bed, the wall) takes the sphere's own
radius, as YADE does for a body with no radius of its own.

Damping: for a head-on impact of a pair of effective mass ``m`` the overlap is
a damped oscillator ``m delta'' + gamma_n delta' + k_n delta = 0`` with damping
ratio ``zeta = gamma_n / (2 sqrt(m k_n))``.  With the force cut at zero the
bodies part at the first time ``t_f`` where ``k_n delta + gamma_n delta' = 0``,
``omega_d t_f = pi - 2 asin(zeta)``, faster than the free oscillator would
release them, so the restitution is ``e(zeta) = -delta'(t_f) / v_0``, not
``exp(-pi zeta / sqrt(1 - zeta^2))``.  :func:`damping_ratio` inverts that
relation exactly, so the requested restitution is the one every pair obtains;
``zeta`` runs over ``[0, 1]``, which reaches down to ``e = exp(-2)``
(:data:`LEAST_RESTITUTION`, the critically damped contact).  The overlap
outlasts the force by ``2 zeta / omega_0``: after ``t_f`` the bodies coast
apart at ``e v_0`` through the overlap ``delta(t_f) = 2 zeta e v_0 / omega_0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

#: Least restitution of the force-limited linear contact at a damping ratio of at most 1 (critical damping): e^-2.
LEAST_RESTITUTION = math.exp(-2.0)


def yade_stiffness(young_1: float, radius_1: float, young_2: float, radius_2: float) -> float:
    """Normal stiffness of a contact by YADE's rule, N m-1: half the harmonic mean of ``2 E_i R_i``.

    Parameters
    ----------
    young_1, young_2 : float
        The Young's moduli of the two bodies, Pa.
    radius_1, radius_2 : float
        The radii of the two bodies, m.

    Returns
    -------
    float
        The normal stiffness, N m-1: ``2 a b / (a + b)`` with ``a = E_1 R_1``, ``b = E_2 R_2``.

    Examples
    --------
    >>> yade_stiffness(1e7, 0.01, 1e7, 0.01)
    100000.0
    """
    a, b = young_1 * radius_1, young_2 * radius_2
    return 2.0 * a * b / (a + b)


@dataclass(frozen=True)
class Rebound:
    """A head-on impact of the force-limited linear contact, times in units of ``1 / omega_0``.

    Attributes
    ----------
    restitution : float
        Separation over approach speed.
    force_time : float
        ``omega_0`` times the time the force acts.
    overlap_time : float
        ``omega_0`` times the time the bodies overlap (the force time plus the coasting ``2 zeta``).
    """

    restitution: float
    force_time: float
    overlap_time: float


def rebound(zeta: float) -> Rebound:
    """The impact of the force-limited linear contact at damping ratio ``zeta`` in ``[0, 1]``.

    At ``zeta = 1`` (critical damping) the limits are taken: ``e = exp(-2)``,
    force time 2, overlap time 4.

    >>> r = rebound(0.0)
    >>> (r.restitution, r.force_time / math.pi, r.overlap_time / math.pi)
    (1.0, 1.0, 1.0)
    """
    if not 0.0 <= zeta <= 1.0:
        raise ValueError(f"damping ratio must lie in [0, 1]; got {zeta!r}")
    root = math.sqrt(1.0 - zeta * zeta)
    if root == 0.0:
        return Rebound(LEAST_RESTITUTION, 2.0, 4.0)
    t_force = (math.pi - 2.0 * math.asin(zeta)) / root
    phase = root * t_force
    speed = math.exp(-zeta * t_force) * (math.cos(phase) - zeta / root * math.sin(phase))
    return Rebound(-speed, t_force, t_force + 2.0 * zeta)


def damping_ratio(restitution: float) -> float:
    """The damping ratio at which the force-limited linear contact rebounds with ``restitution``.

    Parameters
    ----------
    restitution : float
        In ``[LEAST_RESTITUTION, 1]``.

    Returns
    -------
    float
        ``zeta`` in ``[0, 1]`` with ``rebound(zeta).restitution == restitution`` to 1e-14.

    >>> round(rebound(damping_ratio(0.5)).restitution, 12)
    0.5
    """
    if not LEAST_RESTITUTION <= restitution <= 1.0:
        raise ValueError(f"restitution must lie in [e^-2 = {LEAST_RESTITUTION:.6f}, 1]; got {restitution!r}")
    if restitution == 1.0:
        return 0.0
    if restitution == LEAST_RESTITUTION:
        return 1.0
    # e(zeta) falls monotonically from 1 at zeta = 0 to e^-2 at zeta = 1
    return float(brentq(lambda z: rebound(z).restitution - restitution, 0.0, 1.0, xtol=1e-15, rtol=1e-15))


@dataclass(frozen=True)
class LinearPair:
    """One pair of bodies under the linear law, as a head-on impact sees it.

    Attributes
    ----------
    stiffness : float
        Normal stiffness ``k_n``, N m-1.
    tangential_stiffness : float
        ``k_t``, N m-1.
    mass : float
        Effective mass of the impact, kg: ``m1 m2 / (m1 + m2)``, or the sphere's
        mass against a plane or a fixed grain.
    restitution : float
        Requested (and obtained) restitution.
    """

    stiffness: float
    tangential_stiffness: float
    mass: float
    restitution: float

    @property
    def zeta(self) -> float:
        """Damping ratio that gives the restitution under the force limit."""
        return damping_ratio(self.restitution)

    @property
    def omega(self) -> float:
        """Undamped angular frequency ``sqrt(k_n / m)``, s-1."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def damping(self) -> float:
        """Absolute normal damping coefficient ``gamma_n = 2 zeta sqrt(m k_n)``, kg s-1."""
        return 2.0 * self.zeta * math.sqrt(self.mass * self.stiffness)

    @property
    def critical_time(self) -> float:
        """Undamped half period ``pi sqrt(m / k_n)``, s: the time-step reference of the linear law."""
        return math.pi / self.omega

    @property
    def contact_time(self) -> float:
        """Time the bodies of a head-on impact overlap, s."""
        return rebound(self.zeta).overlap_time / self.omega


def linear_pair(
    young_1: float,
    radius_1: float,
    mass_1: float,
    young_2: float,
    radius_2: float | None,
    mass_2: float,
    restitution: float,
    stiffness_ratio: float,
) -> LinearPair:
    """The linear-law pair of a sphere (1) and a body (2).

    Parameters
    ----------
    young_1, radius_1, mass_1 : float
        The sphere: Pa, m, kg.
    young_2 : float
        The other body's Young's modulus, Pa.
    radius_2 : float or None
        Its radius, m; None for a plane (it takes the sphere's radius).
    mass_2 : float
        Its mass, kg; ``math.inf`` for a body that does not move (a plane, a fixed grain).
    restitution, stiffness_ratio : float
        Of the contact: ``e`` and ``k_t / k_n``.
    """
    kn = yade_stiffness(young_1, radius_1, young_2, radius_1 if radius_2 is None else radius_2)
    mass = mass_1 if math.isinf(mass_2) else mass_1 * mass_2 / (mass_1 + mass_2)
    return LinearPair(kn, stiffness_ratio * kn, mass, restitution)
