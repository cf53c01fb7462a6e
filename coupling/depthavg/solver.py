"""A shock-capturing finite-volume solver of the Savage-Hutter equations along a chute, batched over scenes.

The layer (depth-averaged velocity ``u`` along the bed, volume fraction
``phi``, particle volume per unit bed area ``q = phi h`` with ``h`` the
thickness normal to the bed) obeys, in the frame of the bed (x downslope),

    d_t q + d_x (q u) = 0
    d_t (q u) + d_x (q u^2 + k g cos(a) q h / 2) = g q sin(a) - mu_b g q cos(a) sign(u)

(Savage & Hutter 1989, momentum shape factor 1; the bulk's depth-integrated
pressure is ``rho_p k g cos(a) phi h^2 / 2 = rho_p k g cos(a) q h / 2``).  The
solver's variable is the *packed thickness* ``hp = q / phi_rest``: the
thickness the layer would have at its rest volume fraction ``phi_rest``
(``Batch.phi_rest``; with a constant volume fraction it is the thickness).  In
it the equations are Savage-Hutter's with the earth pressure ``k`` scaled by
``phi_rest / phi``:

    d_t hp + d_x (hp u) = 0
    d_t (hp u) + d_x (hp u^2 + (k phi_rest / phi) g cos(a) hp^2 / 2) = g hp sin(a) - mu_b g hp cos(a) sign(u)

so that particle volume and momentum are conserved exactly whatever ``phi``
does, and a constant ``phi = phi_rest`` is the constant-phi solver bit for bit
(the scale is exactly 1).  ``phi`` is the rest value, or the dilatancy closure
of :func:`dilatancy_volume_fraction` (``dilatancy`` rows).  The scheme:

* **HLL fluxes** (Harten, Lax & van Leer; Einfeldt's wave speeds
  ``u -+ sqrt(k g cos(a) h)``), first order, explicit, with the time step of
  :attr:`Numerics.cfl` times the cell over the fastest wave.  With
  ``cfl <= 0.5`` the update keeps ``h >= 0`` (positivity at the wet-dry
  front); cells thinner than :data:`DRY` times the batch's reference thickness
  carry no momentum (their mass is kept).
* **Coulomb friction as a threshold** (the treatment of Mangeney et al. 2003):
  after the flux and gravity update, a cell whose momentum is smaller than the
  friction impulse ``dt mu_b g cos(a) h`` stops within the step; otherwise the
  impulse is taken off its momentum.  Friction never reverses the flow.
* **Pouliquen's law as an option** (``pouliquen`` rows): the friction
  coefficient of a cell is ``mu(h, Fr) = tan d1 + (tan d2 - tan d1) /
  (1 + beta h / (L Fr))`` (Pouliquen & Forterre 2002, the depth-averaged mu(I)
  law), evaluated at the step's old velocity (so a steady uniform flow at
  ``Fr = beta h / h_stop(a)``, ``h_stop = L (tan d2 - tan a) / (tan a -
  tan d1)``, is an exact fixed point of the update), applied through the same
  threshold; at rest it is ``tan d1``.
* **A layer at rest stays at rest**: between two cells that both carry no
  momentum the mass flux is zero (HLL's numerical diffusion would otherwise
  flatten a deposit held by friction) and the momentum flux is the mean of
  their pressures; a cell whose net pressure and gravity force stays below
  the friction threshold keeps zero momentum, so a deposit is exactly steady.
* **Dilatancy** (``dilatancy`` rows): ``phi`` follows the local state
  through :func:`dilatancy_volume_fraction`; the HLL wave speeds are then the
  exact characteristic speeds of the closed system (:func:`_wave_speeds`),
  so the positivity argument is unchanged.  At rest ``phi = phi_rest``: a
  deposit stays at rest at its packed volume fraction, and the rest rule and
  the wall's static load are those of the constant-phi layer.
* **Walls** reflect (a ghost cell of equal thickness and opposite momentum).
  The wall force per unit width is the HLL momentum flux through the wall
  face: depth-integrated pressure plus the momentum flux that the wall
  removes.  The upper end is a wall too, or a uniform inflow (for tests).
* **Earth pressure**: a constant ``k``, or Savage-Hutter's active and passive
  coefficients (``k_act`` where the flow stretches, ``d_x u >= 0`` between wet
  cells, ``k_pass`` where it is compressed).

Every array has a leading batch axis (one row per scene); each scene keeps
its own clock and time step, so a batch of scenes runs in one loop of numpy
operations on ``(batch, cells)`` arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

#: Cells thinner than this share of the batch's reference thickness are dry: no momentum (their mass is kept).
DRY = 1e-9
#: Most time steps of one run (a scene that needs more is refused before it starts, by the caller's estimate).
MAX_STEPS = 50_000_000


def earth_pressure_coefficients(internal_friction_deg: ArrayLike, bed_friction: ArrayLike) -> np.ndarray:
    """Savage-Hutter's active and passive earth-pressure coefficients.

    ``k_act/pass = 2 (1 -+ sqrt(1 - cos^2(phi) (1 + tan^2(delta)))) / cos^2(phi) - 1``, with ``phi`` the
    internal and ``delta = atan(mu_b)`` the bed friction angle (Savage & Hutter 1989, eq. 3.6); it needs
    ``phi >= delta``.

    Parameters
    ----------
    internal_friction_deg : array_like
        Internal friction angle, degrees.
    bed_friction : array_like
        Bed friction coefficient mu_b = tan(delta).

    Returns
    -------
    numpy.ndarray
        Shape ``(2, ...)``: ``k_act``, ``k_pass``.

    Examples
    --------
    >>> [round(float(k), 6) for k in earth_pressure_coefficients(30.0, 0.0)]
    [0.333333, 3.0]
    """
    cos2 = np.cos(np.radians(internal_friction_deg)) ** 2
    mu = np.asarray(bed_friction, dtype=float)
    root = np.sqrt(np.maximum(1.0 - cos2 * (1.0 + mu**2), 0.0))
    return np.stack([2.0 * (1.0 - root) / cos2 - 1.0, 2.0 * (1.0 + root) / cos2 - 1.0])


@dataclass(frozen=True)
class Batch:
    """The parameters of a batch of ``B`` runs (arrays of shape ``(B,)``) and its common cell count.

    ``k_active`` and ``k_passive`` are equal (to ``k``) for a constant earth pressure.
    ``inflow_h`` and ``inflow_u`` set a uniform inflow at the upper end where
    ``inflow_h > 0``; elsewhere the upper end is a wall.  ``frame_interval`` and
    ``force_interval`` are the times between recorded frames and between wall-force
    samples (each one the mean over its interval); ``duration`` the end time.
    ``pouliquen`` (1 or 0 per run; None: every run Coulomb) chooses Pouliquen's law for a run, with
    ``tan_delta1``, ``tan_delta2``, ``beta`` and ``stop_length`` (m); ``mu_b`` is then not read.
    ``dilatancy`` (1 or 0 per run; None: every run at its constant ``phi_rest``) chooses the dilatancy
    closure (:func:`dilatancy_volume_fraction`) for a run, with ``phi_rest``, ``phi_min``,
    ``inertial_scale`` and ``grain`` (the grain diameter, m).  ``phi_rest`` (None: 1) only scales the
    recorded volume fraction of a constant run: its thickness variable is then the thickness itself.
    The initial state, the inflow and the recorded ``h`` are packed thicknesses ``q / phi_rest``.
    """

    cells: int
    length: np.ndarray
    slope_deg: np.ndarray
    mu_b: np.ndarray
    k_active: np.ndarray
    k_passive: np.ndarray
    cfl: np.ndarray
    duration: np.ndarray
    frame_interval: np.ndarray
    force_interval: np.ndarray
    gravity: float
    inflow_h: np.ndarray
    inflow_u: np.ndarray
    pouliquen: np.ndarray | None = None
    tan_delta1: np.ndarray | None = None
    tan_delta2: np.ndarray | None = None
    beta: np.ndarray | None = None
    stop_length: np.ndarray | None = None
    dilatancy: np.ndarray | None = None
    phi_rest: np.ndarray | None = None
    phi_min: np.ndarray | None = None
    inertial_scale: np.ndarray | None = None
    grain: np.ndarray | None = None

    @property
    def size(self) -> int:
        """The number of scenes in the batch."""
        return int(self.length.size)

    def column(self, name: str) -> np.ndarray:
        """A parameter as a float64 column ``(B, 1)`` that broadcasts against ``(B, cells)`` arrays."""
        return np.asarray(getattr(self, name), dtype=float).reshape(-1, 1)


@dataclass(frozen=True)
class Result:
    """The recorded history of a batch.

    ``frame_time`` ``(B, F)``, ``h`` (the packed thickness ``q / phi_rest``, m), ``u`` and ``phi``
    (the volume fraction) ``(B, F, cells)`` at the frames (NaN beyond a run's last frame; ``phi`` is
    ``phi_rest`` in dry cells); ``force_time`` ``(B, S)`` and
    ``wall_force`` ``(B, S)``: the mean over each force interval of the wall
    face's momentum flux per unit width and bulk density, m3 s-2 (NaN beyond a
    run's last sample); ``steps`` ``(B,)`` the time steps each run took.
    """

    frame_time: np.ndarray
    h: np.ndarray
    u: np.ndarray
    force_time: np.ndarray
    wall_force: np.ndarray
    steps: np.ndarray
    phi: np.ndarray


def _velocity(h: np.ndarray, m: np.ndarray, dry: np.ndarray) -> np.ndarray:
    return np.divide(m, h, out=np.zeros_like(m), where=h > dry)


def _earth_pressure(batch: Batch, u: np.ndarray, u_left: np.ndarray, wet: np.ndarray) -> np.ndarray:
    """k per cell: active where the flow stretches (``d_x u >= 0``), passive where it is compressed.

    ``d_x u`` is taken between wet cells only (one-sided at a front: a dry neighbour has no velocity), and a
    difference within 1e-9 of the run's fastest speed counts as none (a uniform layer is not compressed by
    round-off).
    """
    k_act, k_pass = batch.column("k_active"), batch.column("k_passive")
    if np.array_equal(k_act, k_pass):
        return np.broadcast_to(k_act, u.shape)
    padded = np.concatenate([u_left, u, -u[:, -1:]], axis=1)
    wet_padded = np.concatenate([np.ones_like(wet[:, :1]), wet, np.ones_like(wet[:, :1])], axis=1)
    right = np.where(wet_padded[:, 2:], padded[:, 2:] - u, 0.0)
    left = np.where(wet_padded[:, :-2], u - padded[:, :-2], 0.0)
    tolerance = 1e-9 * np.abs(padded).max(axis=1, keepdims=True)
    return np.where(right + left >= -tolerance, k_act, k_pass)


def dilatancy_volume_fraction(
    h: ArrayLike, u: ArrayLike, g_cos: ArrayLike, phi_rest: ArrayLike, phi_min: ArrayLike, inertial_scale, grain
) -> np.ndarray:
    """The dilatancy closure: the volume fraction of a layer of packed thickness ``h`` sliding at ``u``.

    ``phi = phi_min + (phi_rest - phi_min) / (1 + I / I_c)`` with the layer's inertial number
    ``I = d |u| / (h sqrt(g cos(a) h))`` taken on its packed thickness ``h = q / phi_rest``.

    Derivation.  Forterre & Pouliquen (2008) measure, in steady dense flows, a volume fraction that
    falls linearly with the inertial number, ``phi = phi_max - (phi_max - phi_min) I`` (Da Cruz et al.
    2005; the law of ``phi`` in the mu(I) rheology); Pailha & Pouliquen (2009) and Iverson & George
    (2014) carry it into depth-averaged models as a volume fraction that relaxes towards that
    equilibrium ``phi_eq(I)``.  Here the relaxation is taken as instantaneous (the layer is at
    ``phi_eq`` everywhere: its relaxation length, a few grains, is below a cell), and the depth-averaged
    inertial number of a Bagnold profile, ``u = (2/5) I sqrt(phi g cos h) h / d``, is
    ``I = (5/2) d u / (h sqrt(phi g cos h))``; its constants (5/2, ``sqrt(phi)``) and the use of the
    packed thickness, which keeps the closure explicit in the conserved variables (no inner
    iteration per step), are absorbed in ``I_c``.  To first order in ``I`` the closure is the linear
    law with slope ``(phi_rest - phi_min) / I_c``; unlike it, it stays in ``(phi_min, phi_rest]`` for
    every ``I`` (thin, fast fronts dilate towards ``phi_min`` and never to zero or below), and
    ``I = 0`` (rest, or a dry cell) gives ``phi_rest``: a deposit is packed.

    Parameters
    ----------
    h : array_like
        Packed thickness ``q / phi_rest`` per cell, m (>= 0).
    u : array_like
        Depth-averaged velocity per cell, m/s.
    g_cos : array_like
        Gravity normal to the bed, m/s2.
    phi_rest, phi_min : array_like
        Volume fraction at rest and the dilute limit (``0 < phi_min <= phi_rest``).
    inertial_scale : array_like
        ``I_c`` (> 0): the inertial number at which the layer has dilated half-way.
    grain : array_like
        Grain diameter d, m.

    Returns
    -------
    numpy.ndarray
        The volume fraction per cell (``phi_rest`` where ``h = 0``).

    Examples
    --------
    >>> round(float(dilatancy_volume_fraction(0.01, 0.5, 9.81, 0.6, 0.2, 0.5, 0.01)), 6)
    0.295403
    """
    return _dilatancy(h, u, g_cos, phi_rest, phi_min, inertial_scale, grain)[0]


def _dilatancy(h, u, g_cos, phi_rest, phi_min, inertial_scale, grain) -> tuple[np.ndarray, np.ndarray]:
    """The closure's volume fraction and its spread rate ``r = -d ln(phi) / d ln(I) / |u|`` (s/m) per cell.

    ``r`` is finite at ``u = 0`` (``ln phi`` falls linearly with ``|u|`` there); it is 0 in dry cells.
    """
    h = np.asarray(h, dtype=float)
    shape = np.broadcast(h, u).shape
    per_speed = np.divide(
        np.asarray(grain, dtype=float) / inertial_scale,
        h * np.sqrt(g_cos * h),
        out=np.zeros(shape),
        where=np.broadcast_to(h > 0, shape),
    )
    x = per_speed * np.abs(u)
    drop = np.asarray(phi_rest, dtype=float) - phi_min
    phi = phi_min + drop / (1.0 + x)
    return phi, drop * per_speed / ((1.0 + x) ** 2 * phi)


def _wave_speeds(
    u: np.ndarray, h: np.ndarray, k: np.ndarray, g_cos: np.ndarray, spread: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The slow and fast characteristic speeds of a cell of the dilatant layer.

    With the pressure ``P = k g cos hp^2 / 2`` (``k`` already scaled by ``phi_rest / phi``) and
    ``eps = -d ln(phi) / d ln(I) = spread |u|``, ``I`` going as ``|m| hp^(-5/2)``: ``dP/dhp = c2 (1 - 5 eps / 4)``
    and ``dP/dm = c2 eps / (2 u)``, ``c2 = k g cos hp``; the Jacobian's eigenvalues are
    ``u + s -+ sqrt(c2 (1 - 3 eps / 4) + s^2)``, ``s = dP/dm / 2``.  The closure keeps ``eps < 1``, so
    the system is hyperbolic; with ``spread = 0`` these are ``u -+ sqrt(k g cos hp)`` bit for bit.
    """
    c2 = k * g_cos * h
    shift = 0.25 * c2 * spread * np.sign(u)
    root = np.sqrt(c2 * (1.0 - 0.75 * spread * np.abs(u)) + shift * shift)
    return u + shift - root, u + shift + root


def hll_fluxes(
    h: np.ndarray,
    m: np.ndarray,
    k: np.ndarray,
    g_cos: np.ndarray,
    left: tuple,
    dry: np.ndarray,
    spread: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass and momentum fluxes through every face ``(B, cells + 1)``, and the fastest wave of each run.

    ``left`` is the ghost state ``(h, m, k)`` beyond the upper end (``(h, m, k, spread)`` with a
    ``spread``: the dilatancy closure's per cell, :func:`_dilatancy`, whose wave speeds
    :func:`_wave_speeds` then gives); the lower end is a reflecting wall.  Between two cells without
    momentum the mass flux is zero and the momentum flux the mean of their pressures (the rest rule of
    the module docstring).

    Parameters
    ----------
    h : numpy.ndarray
        The packed thickness of every cell ``(B, cells)``, m.
    m : numpy.ndarray
        The momentum per area over the density of every cell, ``h u``, ``(B, cells)``, m2 s-1.
    k : numpy.ndarray
        The earth pressure coefficient of every cell ``(B, cells)`` (scaled by ``phi_rest / phi`` with the
        dilatancy closure).
    g_cos : numpy.ndarray
        Gravity's component normal to the bed of each run, m s-2 (broadcast against ``h``).
    left : tuple
        The ghost state beyond the upper end, ``(h, m, k)`` or ``(h, m, k, spread)``, each ``(B, 1)``.
    dry : numpy.ndarray
        The thickness at or below which a cell has no velocity, m (broadcast against ``h``).
    spread : numpy.ndarray or None, optional
        The dilatancy closure's spread of every cell ``(B, cells)``; None with a constant volume fraction.

    Returns
    -------
    tuple of numpy.ndarray
        The mass flux (m2 s-1) and the momentum flux (m3 s-2) through every face, ``(B, cells + 1)``, and the
        fastest wave speed of each run ``(B, 1)``, m s-1.
    """
    h_l = np.concatenate([left[0], h], axis=1)
    m_l = np.concatenate([left[1], m], axis=1)
    k_l = np.concatenate([left[2], k], axis=1)
    h_r = np.concatenate([h, h[:, -1:]], axis=1)
    m_r = np.concatenate([m, -m[:, -1:]], axis=1)
    k_r = np.concatenate([k, k[:, -1:]], axis=1)
    u_l, u_r = _velocity(h_l, m_l, dry), _velocity(h_r, m_r, dry)
    p_l, p_r = 0.5 * k_l * g_cos * h_l**2, 0.5 * k_r * g_cos * h_r**2
    f_l = (m_l, m_l * u_l + p_l)
    f_r = (m_r, m_r * u_r + p_r)
    if spread is None:
        c_l, c_r = np.sqrt(k_l * g_cos * h_l), np.sqrt(k_r * g_cos * h_r)
        slow_l, fast_l, slow_r, fast_r = u_l - c_l, u_l + c_l, u_r - c_r, u_r + c_r
    else:
        slow_l, fast_l = _wave_speeds(u_l, h_l, k_l, g_cos, np.concatenate([left[3], spread], axis=1))
        slow_r, fast_r = _wave_speeds(u_r, h_r, k_r, g_cos, np.concatenate([spread, spread[:, -1:]], axis=1))
    s_l = np.minimum(np.minimum(slow_l, slow_r), 0.0)
    s_r = np.maximum(np.maximum(fast_l, fast_r), 0.0)
    span = s_r - s_l
    wet = span > 0
    safe = np.where(wet, span, 1.0)
    fluxes = []
    for fl, fr, ql, qr in zip(f_l, f_r, (h_l, m_l), (h_r, m_r)):
        flux = (s_r * fl - s_l * fr + s_l * s_r * (qr - ql)) / safe
        fluxes.append(np.where(wet, flux, 0.0))
    rest = (m_l == 0.0) & (m_r == 0.0)
    mass = np.where(rest, 0.0, fluxes[0])
    momentum = np.where(rest, 0.5 * (p_l + p_r), fluxes[1])
    return mass, momentum, np.maximum(-s_l, s_r).max(axis=1, keepdims=True)


def pouliquen_friction(
    h: np.ndarray, u: np.ndarray, g_cos: ArrayLike, tan_delta1: ArrayLike, tan_delta2: ArrayLike, beta, stop_length
) -> np.ndarray:
    """Pouliquen's depth-averaged friction ``tan d1 + (tan d2 - tan d1) Fr / (Fr + beta h / L)``; ``tan d1`` at rest.

    Parameters
    ----------
    h, u : numpy.ndarray
        Thickness (m, >= 0) and velocity (m/s) per cell.
    g_cos : array_like
        Gravity normal to the bed, m/s2.
    tan_delta1, tan_delta2, beta, stop_length : array_like
        The law's parameters (``stop_length`` L in m).

    Returns
    -------
    numpy.ndarray
        The friction coefficient per cell (``tan d1`` where the cell is dry or at rest).
    """
    h = np.asarray(h, dtype=float)
    froude = np.divide(np.abs(u), np.sqrt(g_cos * h), out=np.zeros(np.broadcast(h, u).shape), where=h > 0)
    scale = np.asarray(beta, dtype=float) * h / np.asarray(stop_length, dtype=float)
    total = froude + scale
    share = np.divide(froude, total, out=np.zeros(total.shape), where=total > 0)
    return tan_delta1 + (np.asarray(tan_delta2) - tan_delta1) * share


def _bed_friction(batch: Batch, h: np.ndarray, u: np.ndarray, g_cos: np.ndarray) -> np.ndarray:
    """Each cell's bed friction coefficient: the run's ``mu_b`` (Coulomb) or Pouliquen's law at ``h, u``."""
    mu = batch.column("mu_b")
    if batch.pouliquen is None or not np.any(batch.pouliquen):
        return mu
    laws = [batch.column(n) for n in ("tan_delta1", "tan_delta2", "beta", "stop_length")]
    return np.where(batch.column("pouliquen") > 0, pouliquen_friction(h, u, g_cos, *laws), mu)


def _volume_fraction(batch: Batch, h: np.ndarray, u: np.ndarray, g_cos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each cell's volume fraction and the closure's spread rate (:func:`_dilatancy`; 0 for a constant run)."""
    rest = batch.column("phi_rest")
    laws = [batch.column(n) for n in ("phi_min", "inertial_scale", "grain")]
    phi, spread = _dilatancy(h, u, g_cos, rest, *laws)
    on = batch.column("dilatancy") > 0
    return np.where(on, phi, rest), np.where(on, spread, 0.0)


def _friction(m_star: np.ndarray, impulse: np.ndarray) -> np.ndarray:
    """Coulomb friction as a threshold: stop within the step, or take the impulse off; never reverse."""
    return np.where(np.abs(m_star) <= impulse, 0.0, m_star - np.copysign(impulse, m_star))


def run(batch: Batch, h0: np.ndarray, u0: np.ndarray) -> Result:
    """Integrate a batch from its initial state and record its frames and wall force.

    Long because it is one explicit time loop over the batch: the state (``h``, ``m``, each run's time, frame
    and sample counters, the wall's impulse) is updated in place each step by the flux, source and friction
    stages and read by the frame and force records; split, each stage would take and return all of it.

    Parameters
    ----------
    batch : Batch
        The runs' parameters.
    h0, u0 : numpy.ndarray
        Initial packed thickness ``q / phi_rest`` (m) and velocity (m/s) per cell, ``(B, cells)``.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        Initial states of the wrong shape, negative or non-finite.
    """
    shape = (batch.size, batch.cells)
    if h0.shape != shape or u0.shape != shape:
        raise ValueError(f"initial h and u must have shape {shape}; got {h0.shape} and {u0.shape}")
    if not (np.all(np.isfinite(h0)) and np.all(np.isfinite(u0)) and np.all(h0 >= 0)):
        raise ValueError("initial h must be finite and >= 0, and initial u finite")
    g = batch.gravity
    slope = np.radians(batch.column("slope_deg"))
    g_cos, g_sin = g * np.cos(slope), g * np.sin(slope)
    dx = batch.column("length") / batch.cells
    cfl, end = batch.column("cfl"), batch.column("duration")
    frame_dt, force_dt = batch.column("frame_interval"), batch.column("force_interval")
    inflow = batch.column("inflow_h") > 0
    in_h, in_m = batch.column("inflow_h"), batch.column("inflow_h") * batch.column("inflow_u")
    reference = np.maximum(h0.max(axis=1, keepdims=True), in_h)
    dry = DRY * np.where(reference > 0, reference, 1.0)
    dilatant = batch.dilatancy is not None and bool(np.any(batch.dilatancy))
    phi_rest = batch.column("phi_rest") if batch.phi_rest is not None else np.full((batch.size, 1), np.nan)

    n_frames = int(np.max(np.floor(end / frame_dt + 1e-9))) + 1
    n_forces = int(np.max(np.floor(end / force_dt + 1e-9)))
    frames_h = np.full((batch.size, n_frames, batch.cells), np.nan)
    frames_u = np.full_like(frames_h, np.nan)
    frames_phi = np.full_like(frames_h, np.nan)
    frame_time = np.full((batch.size, n_frames), np.nan)
    forces = np.full((batch.size, max(n_forces, 1)), np.nan)
    force_time = np.full_like(forces, np.nan)
    rows = np.arange(batch.size)

    h = h0.astype(float).copy()
    m = np.where(h > dry, h * u0, 0.0)
    t = np.zeros((batch.size, 1))
    frame = np.zeros(batch.size, dtype=np.int64)
    sample = np.zeros(batch.size, dtype=np.int64)
    impulse_sum = np.zeros((batch.size, 1))
    steps = np.zeros(batch.size, dtype=np.int64)

    def record_frames(mask: np.ndarray) -> None:
        which = rows[mask]
        frames_h[which, frame[which]] = h[which]
        u_now = _velocity(h, m, dry)
        frames_u[which, frame[which]] = u_now[which]
        phi = _volume_fraction(batch, h, u_now, g_cos)[0] if dilatant else np.broadcast_to(phi_rest, h.shape)
        frames_phi[which, frame[which]] = phi[which]
        frame_time[which, frame[which]] = t[which, 0]
        frame[which] += 1

    record_frames(np.ones(batch.size, dtype=bool))
    active = (t < end)[:, 0]
    while active.any():
        next_frame = frame[:, None] * frame_dt  # the n-th frame and sample times, never a running sum
        next_force = (sample[:, None] + 1) * force_dt
        u = _velocity(h, m, dry)
        u_ghost = np.where(inflow, batch.column("inflow_u"), -u[:, :1])
        k = _earth_pressure(batch, u, u_ghost, h > dry)
        left_h, left_m = np.where(inflow, in_h, h[:, :1]), np.where(inflow, in_m, -m[:, :1])
        spread, thickness = None, 1.0  # the layer's thickness over its packed thickness
        if dilatant:
            phi, spread = _volume_fraction(batch, h, u, g_cos)
            ghost_phi, ghost_spread = _volume_fraction(batch, left_h, u_ghost, g_cos)
            thickness = phi_rest / phi
            left: tuple = (left_h, left_m, k[:, :1] * (phi_rest / ghost_phi), ghost_spread)
            k = k * thickness
        else:
            left = (left_h, left_m, k[:, :1])
        mass_flux, momentum_flux, fastest = hll_fluxes(h, m, k, g_cos, left, dry, spread)
        stable = np.where(fastest > 0, cfl * dx / np.where(fastest > 0, fastest, 1.0), np.inf)
        event = np.minimum(np.minimum(next_frame, next_force), end)
        event = np.where(end - event < 1e-9 * np.minimum(frame_dt, force_dt), end, event)  # no sliver of a step
        reached = active[:, None] & (stable >= event - t)
        dt = np.where(active[:, None], np.minimum(stable, event - t), 0.0)
        h_new = h - dt / dx * (mass_flux[:, 1:] - mass_flux[:, :-1])
        m_star = m - dt / dx * (momentum_flux[:, 1:] - momentum_flux[:, :-1]) + dt * g_sin * h_new
        mu = _bed_friction(batch, h_new * thickness, u, g_cos)
        m = np.where(h_new > dry, _friction(m_star, dt * mu * g_cos * h_new), 0.0)
        h = h_new
        impulse_sum += dt * momentum_flux[:, -1:]
        t = np.where(reached, event, t + dt)
        steps += active
        if np.any(steps > MAX_STEPS):
            raise ValueError(f"a run needs more than {MAX_STEPS} time steps; coarsen depth_averaged.cells")
        at_force = (reached & (event >= next_force - 1e-9 * force_dt))[:, 0]
        if at_force.any():
            which = rows[at_force]
            forces[which, sample[which]] = impulse_sum[which, 0] / force_dt[which, 0]
            force_time[which, sample[which]] = t[which, 0]
            sample[which] += 1
            impulse_sum[which] = 0.0
        at_frame = (reached & (event >= next_frame - 1e-9 * frame_dt))[:, 0]
        if at_frame.any():
            record_frames(at_frame)
        active = (t < end)[:, 0]
    return Result(frame_time, frames_h, frames_u, force_time, forces, steps, frames_phi)


def cell_centres(length: float, cells: int) -> np.ndarray:
    """Centres of ``cells`` equal cells on ``[0, length]``, m.

    Parameters
    ----------
    length : float
        The length divided, m.
    cells : int
        The number of cells.

    Returns
    -------
    numpy.ndarray
        The ``cells`` centres, m, increasing.
    """
    return (np.arange(cells) + 0.5) * (length / cells)
