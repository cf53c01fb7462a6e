r"""The granular bore: jump conditions between the incoming flow and the dead zone.

Derivation
----------
In the chute frame (x along the bed, downslope positive), the incoming flow of
thickness :math:`h_1`, depth-averaged velocity :math:`u_1 > 0` and volume
fraction :math:`\phi_1` meets, across a shock moving at :math:`v_n`, material at
rest (:math:`u_2 = 0`) of thickness :math:`h_2` and volume fraction
:math:`\phi_2 = \phi_{dz}`.  Mass and momentum conservation across the shock
(seed paper, Eqs. 1-2, hydrostatic pressure, plug flow, no source) read

.. math::

    \phi_1 h_1 (u_1 - v_n) = -\phi_2 h_2 v_n, \qquad
    \phi_1 h_1 u_1 (u_1 - v_n) + \tfrac12 \phi_1 g h_1^2 \cos\alpha
        = \tfrac12 \phi_2 g h_2^2 \cos\alpha .

With :math:`x = h_2/h_1`, :math:`\lambda = \phi_2/\phi_1` and
:math:`Fr_1^2 = u_1^2/(g h_1 \cos\alpha)`, mass gives
:math:`v_n = -u_1/(\lambda x - 1)` (Eq. 3) and momentum then gives

.. math::

    x^3 - \frac{x^2}{\lambda} - \frac{1 + 2Fr_1^2}{\lambda} x + \frac{1}{\lambda^2} = 0 ,

which is the printed Eq. 4 with the sign of :math:`A` corrected
(:math:`A = -1/\lambda`, not :math:`+1/\lambda`).

Well-conditioned unknown
------------------------
The bore speed needs :math:`s = \lambda x - 1`, which vanishes for a weak bore
(:math:`\lambda \to 1`, :math:`Fr_1 \to 0`), while :math:`s` itself grows as
:math:`\sqrt{\lambda}` for a dilute flow (:math:`\phi_1 \to 0`); the unknown is
therefore :math:`z = \rho s = x/\rho - \rho`, with :math:`\rho = \lambda^{-1/2}
= \sqrt{\phi_1/\phi_2}`, which is neither.  With :math:`\varepsilon = 1 - \rho^2
= (\phi_2 - \phi_1)/\phi_2` and :math:`F = Fr_1^2` the cubic becomes

.. math::

    h(z) = z^3 + 2\rho z^2 - (\varepsilon + 2F) z - 2\rho F = 0 ,

whose coefficients are at most :math:`1 + 2F` whatever :math:`\lambda`: no
intermediate overflows for any :math:`\phi_1 > 0`, down to the smallest
subnormal (:math:`\lambda` itself, up to 1e323, is never formed).
:math:`h(0) = -2\rho F < 0`, :math:`h(-\rho) = \rho > 0`: the cubic has one
root below :math:`-\rho`, one in :math:`(-\rho, 0]` and exactly one positive
root, the physical one (the bore moves upslope, :math:`\lambda x > 1`).  It is
found from the initial guess :math:`z_0 = W/(\rho + \sqrt{\rho^2 + W})`,
:math:`W = \varepsilon + 2F + 8\rho^2 F/E`, :math:`E = \varepsilon +
\sqrt{\varepsilon^2 + 16\rho^2 F}` (exact in both the weak-bore and the
strong-bore limits, within 6 % in between) and four Newton steps, which
converge monotonically because :math:`h` is convex for :math:`z > -2\rho/3`.
No quantity is formed as a difference of nearly equal numbers.  Then
:math:`h_2 = h_1 \rho (\rho + z)` and :math:`v_n = -u_1 \rho / z`, and the
Froude number is :math:`u_1 / (\sqrt{g\cos\alpha}\sqrt{h_1})`, exact to
rounding for any :math:`h_1 > 0`; every product is ordered so that no partial
product underflows unless the result does.  In the dilute limit
(:math:`\rho \to 0`) :math:`z \to \sqrt{1 + 2F}`: the bore hardly moves,
:math:`h_2 \to h_1 \sqrt{(1 + 2Fr_1^2)\phi_1/\phi_2}` and :math:`F_s \to
\rho_p \phi_1 h_1 w (u_1^2 + \tfrac12 g h_1 \cos\alpha)`.

The force of the jump on the dead zone (Eq. 9) is evaluated as
:math:`F_s = \rho_p \phi_1 h_1 w\,(u_1^2 (\rho + z)/z + \tfrac12 g h_1 \cos\alpha)`,
which has neither the :math:`0 \cdot \infty` of :math:`u_1^2/(2Fr_1^2)` nor the
:math:`1/(\lambda x - 1)` cancellation.  By the momentum jump condition it equals
the hydrostatic thrust of the bore, :math:`\tfrac12\rho_p\phi_2 g h_2^2\cos\alpha\,w`.

Inputs without a bore
---------------------
Where the incoming section carries no mass (``h1 == 0`` or ``phi1 == 0``) the
result is ``h2 = 0``, ``vn = 0``, ``force = 0`` and ``froude = 0``, whatever
``u1`` is (it may be NaN there: velocity is undefined without mass).  Where the
flow is at rest or moves away from the wall (``u1 <= 0``) no bore forms: ``vn =
0``, ``h2 = h1 sqrt(phi1/phi2)`` (the incoming layer compacted to ``phi2`` at
equal hydrostatic thrust) and ``force`` is the hydrostatic thrust of the
incoming layer, :math:`\tfrac12\rho_p\phi_1 g h_1^2\cos\alpha\,w`; these are the
limits of ``h2`` and ``force`` for :math:`u_1 \to 0^+`.  A Froude number below
1e-150 is treated as a flow at rest; above 1e100 the strong-bore asymptote
:math:`z = \sqrt{2} Fr_1 - \rho/2` is used, exact to rounding there.  Any other
NaN input gives NaN outputs.  ``|u1|`` must not exceed 1e100 m/s.  Results are
float64 whatever the real dtype of the inputs; a result smaller than the
smallest float64 (a dilute flow, ``phi1`` 1e-300, that is also very thin, ``h1``
1e-200) underflows to 0 or a subnormal, as in any float64 arithmetic.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import xarray as xr

from shockmodel._arrays import (
    Array,
    RealLike,
    apply_elementwise,
    as_real,
    check_range,
    check_slope_and_gravity,
    evaluate_in_blocks,
    is_xarray,
    real_inputs,
    relative_imbalance,
)
from shockmodel.constants import GRAVITY

#: Largest volume fraction accepted (a little above random close packing, 0.64,
#: to admit crystallised packings; the face-centred cubic limit is 0.7405).
PHI_MAX = 0.74

_NEWTON_STEPS = 4

#: Froude numbers below this are treated as a flow at rest.
FR_AT_REST = 1e-150
#: Froude numbers above this take the strong-bore asymptote, exact to rounding (the cubic would overflow).
FR_ASYMPTOTIC = 1e100
#: Largest incoming speed accepted, m/s.
U_MAX = 1e100


@dataclass(frozen=True)
class BoreSolution:
    """Solution of the jump conditions, element-wise over the broadcast inputs.

    Attributes
    ----------
    h2 : ndarray or xarray.DataArray
        Bore height normal to the bed, m.
    vn : ndarray or xarray.DataArray
        Bore velocity along the bed, m/s; negative when it moves upslope.
    force : ndarray or xarray.DataArray
        Force of the jump on the dead zone, F_s, N.
    froude : ndarray or xarray.DataArray
        Froude number of the incoming flow, u1 / sqrt(g h1 cos(slope)).
    """

    h2: Array
    vn: Array
    force: Array
    froude: Array

    def to_dataset(self) -> xr.Dataset:
        """Return the solution as an :class:`xarray.Dataset` with CF attributes.

        Returns
        -------
        xarray.Dataset
            Variables ``h2``, ``vn``, ``force_jump`` and ``froude``.
        """
        fields = {"h2": self.h2, "vn": self.vn, "force_jump": self.force, "froude": self.froude}
        arrays = {}
        for name, value in fields.items():
            if not isinstance(value, xr.DataArray):
                raise TypeError("to_dataset needs a solution computed from xarray.DataArray inputs")
            arrays[name] = value.rename(name)
        return xr.Dataset(arrays)


def compression(rho: np.ndarray, eps: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Positive root ``z`` of ``z^3 + 2 rho z^2 - (eps + 2 f) z - 2 rho f = 0``.

    Parameters
    ----------
    rho : ndarray
        ``sqrt(phi1/phi2)``, in (0, 1].
    eps : ndarray
        ``1 - rho^2 = (phi2 - phi1)/phi2``, in [0, 1).
    f : ndarray
        Squared Froude number, > 0.

    Returns
    -------
    ndarray
        The root ``z = rho (lambda x - 1)``, > 0, to a few ulps.
    """
    rho2 = rho * rho
    b = 2.0 * f
    b += eps
    e = eps * eps
    w = np.multiply(rho2, f)
    e += 16.0 * w
    np.sqrt(e, out=e)
    e += eps
    w *= 8.0
    w /= e
    w += b
    z = np.add(rho2, w, out=rho2)
    np.sqrt(z, out=z)
    z += rho
    np.divide(w, z, out=z)
    c = rho * f
    c *= 2.0
    two_rho = 2.0 * rho
    four_rho = 2.0 * two_rho
    h = np.empty_like(z)
    hp = np.empty_like(z)
    for _ in range(_NEWTON_STEPS):
        np.add(z, two_rho, out=h)
        h *= z
        h -= b
        h *= z
        h -= c
        np.multiply(z, 3.0, out=hp)
        hp += four_rho
        hp *= z
        hp -= b
        h /= hp
        z -= h
    return z


def _bore_values(h1, u1, phi1, phi2, rho_p, width, g_h1_cos, fr, h2, vn, force):
    """Write the bore of flows with ``h1, u1, phi1 > 0`` into ``h2, vn, force``."""
    rho = np.sqrt(phi1)
    rho /= np.sqrt(phi2)
    eps = phi2 - phi1
    eps /= phi2
    largest = fr.max() if fr.size else 0.0
    bounded = np.minimum(fr, FR_ASYMPTOTIC) if largest > FR_ASYMPTOTIC else fr
    z = compression(rho, eps, bounded * bounded)
    if largest > FR_ASYMPTOTIC:  # z = sqrt(2) Fr - rho/2 + O(1/Fr): exact to rounding there
        huge = fr > FR_ASYMPTOTIC
        z[huge] = np.sqrt(2.0) * fr[huge] - 0.5 * rho[huge]
    # products ordered so that no partial product is much smaller than the result: none underflows unless it does
    y = rho + z  # rho (1 + s)
    np.multiply(rho, y, out=h2)
    h2 *= h1
    np.divide(u1, z, out=vn)
    vn *= rho
    np.negative(vn, out=vn)
    np.divide(y, z, out=force)
    force *= u1
    force *= u1
    force += 0.5 * g_h1_cos
    force *= rho_p * width
    force *= h1
    force *= phi1


def _no_bore_values(h1, u1, phi1, phi2, rho_p, width, g_h1_cos, fr):
    """``h2, vn, force, froude`` where no bore forms (see the module docstring)."""
    empty = (h1 == 0.0) | (phi1 == 0.0)
    undefined = (np.isnan(h1) | np.isnan(u1) | np.isnan(phi1)) & ~empty
    h2 = np.where(empty, 0.0, h1 * (np.sqrt(phi1) / np.sqrt(phi2)))
    vn = np.zeros_like(h2)
    force = np.where(empty, 0.0, g_h1_cos * (0.5 * rho_p * width) * h1 * phi1)
    froude = np.array(fr)
    for out in (h2, vn, force, froude):
        out[undefined] = np.nan
    return h2, vn, force, froude


def _solve_block(inputs, outputs, g):
    """Fill the output blocks ``h2, vn, force, froude`` from one block of inputs ``h1 .. width``."""
    h1, u1, phi1, phi2, slope_deg, rho_p, width = inputs
    h2, vn, force, froude = outputs
    g_cos = g * np.cos(np.deg2rad(slope_deg))
    g_h1_cos = g_cos * h1
    fr = froude  # the Froude number is an output, and the bore's input
    np.sqrt(h1, out=fr)
    fr *= np.sqrt(g_cos)
    empty = (h1 == 0.0) | (phi1 == 0.0)
    if empty.any():  # Fr = 0 there, whatever u1 is
        np.divide(u1, fr, out=fr, where=~empty)
        fr[empty] = 0.0
    else:
        np.divide(u1, fr, out=fr)
    bore = (fr >= FR_AT_REST) & (phi1 > 0.0)  # u1 > 0 and h1 > 0, not NaN
    if bore.all():
        _bore_values(h1, u1, phi1, phi2, rho_p, width, g_h1_cos, fr, h2, vn, force)
        return
    inputs = [np.broadcast_to(a, h1.shape) for a in (h1, u1, phi1, phi2, rho_p, width, g_h1_cos, fr)]
    picked = [a[bore] for a in inputs]
    outs = [np.empty_like(picked[0]) for _ in range(3)]
    _bore_values(*picked, *outs)
    rest = ~bore
    values = _no_bore_values(*(a[rest] for a in inputs))
    for out, bore_part, rest_part in zip((h2, vn, force, froude), [*outs, picked[-1]], values):
        out[bore] = bore_part
        out[rest] = rest_part


def _solve_kernel(h1, u1, phi1, phi2, slope_deg, rho_p, width, g):
    """Blocked, broadcasting evaluation of the bore on float64 numpy arrays."""
    block = functools.partial(_solve_block, g=g)
    return evaluate_in_blocks(block, (h1, u1, phi1, phi2, slope_deg, rho_p, width), outputs=4, flow=3)


def check_incoming(h1: RealLike, u1: RealLike, phi1: RealLike, phi2: RealLike) -> None:
    """Validate an incoming flow against the dead-zone volume fraction.

    Raises ``ValueError`` naming the first offending input: each must be made
    of real numbers (:func:`shockmodel._arrays.as_real`), ``h1`` >= 0, ``phi1``
    in [0, phi2]; NaN entries are accepted (see the module docstring).  ``u1``
    may have any sign.

    Parameters
    ----------
    h1 : array_like or xarray.DataArray
        Incoming flow thickness normal to the bed, m, >= 0 (NaN accepted).
    u1 : array_like or xarray.DataArray
        Incoming depth-averaged velocity, m/s, of magnitude at most :data:`U_MAX` (NaN accepted).
    phi1 : array_like or xarray.DataArray
        Incoming solid volume fraction, in [0, phi2] (NaN accepted).
    phi2 : array_like or xarray.DataArray
        Dead-zone solid volume fraction, in (0, :data:`PHI_MAX`]; NaN refused.

    Raises
    ------
    ValueError
        An input not made of real numbers or outside its range, or ``phi1`` above ``phi2``; one line naming it.
    """
    check_range("phi2", phi2, 0.0, PHI_MAX)
    check_range("h1", h1, 0.0, None, low_open=False, allow_nan=True)
    check_range("phi1", phi1, 0.0, PHI_MAX, low_open=False, allow_nan=True)
    excess = np.asarray(as_real("phi1", phi1) - as_real("phi2", phi2))
    if np.any(excess > 0.0):
        raise ValueError(f"phi1 must lie in [0, phi2] (a bore compacts the flow); got phi1 - phi2 = {excess.max():g}")
    if np.any(np.abs(np.asarray(as_real("u1", u1))) > U_MAX):
        raise ValueError(f"u1 must lie in [-{U_MAX:g}, {U_MAX:g}] m/s (or be NaN where the section is empty)")


def check_flow_parameters(slope_deg: RealLike, rho_p: RealLike, width: RealLike, g: RealLike) -> None:
    """Validate the parameters shared by all shock-model functions.

    Raises ``ValueError`` naming the parameter and its allowed range.

    Parameters
    ----------
    slope_deg : array_like or xarray.DataArray
        Chute inclination, degrees, in (0, 90).
    rho_p : array_like or xarray.DataArray
        Particle (solid) density, kg/m3, > 0.
    width : array_like or xarray.DataArray
        Chute width, m, > 0.
    g : float
        Gravitational acceleration, m s-2, a scalar > 0.

    Raises
    ------
    ValueError
        A parameter not made of real numbers, outside its range, or ``g`` not a scalar.
    """
    check_slope_and_gravity(slope_deg, g)
    check_range("rho_p", rho_p, 0.0, None)
    check_range("width", width, 0.0, None)


def solve_bore(
    h1: RealLike,
    u1: RealLike,
    phi1: RealLike,
    *,
    phi2: RealLike,
    slope_deg: RealLike,
    rho_p: RealLike,
    width: RealLike,
    g: float = GRAVITY,
) -> BoreSolution:
    """Solve the mass and momentum jump conditions of the granular bore.

    All inputs broadcast against each other: by shape for numpy inputs, by
    dimension name for :class:`xarray.DataArray` inputs (whose results are
    DataArrays with ``units`` and ``long_name``).  Every input may be a
    scalar, a list, a tuple or an array of any integer or floating dtype; the
    computation is in float64.

    Parameters
    ----------
    h1 : array_like or xarray.DataArray
        Incoming flow thickness normal to the bed, m, >= 0.
    u1 : array_like or xarray.DataArray
        Incoming depth-averaged velocity along the bed, m/s (downslope
        positive), in [-1e100, 1e100].
    phi1 : array_like or xarray.DataArray
        Incoming depth-averaged volume fraction, in [0, phi2].
    phi2 : array_like or xarray.DataArray
        Volume fraction behind the jump (the dead zone), in (0, 0.74].
    slope_deg : array_like or xarray.DataArray
        Chute inclination, degrees, in (0, 90).
    rho_p : array_like or xarray.DataArray
        Particle (solid) density, kg/m3, > 0.
    width : array_like or xarray.DataArray
        Chute width, m, > 0.
    g : float
        Gravitational acceleration, m/s2, > 0.

    Returns
    -------
    BoreSolution
        ``h2`` (m), ``vn`` (m/s), ``force`` (F_s, N) and ``froude``, float64.
        Inputs without a bore follow the rules of the module docstring.

    Raises
    ------
    ValueError
        An input that is not made of real numbers (bool, datetime64, str,
        None, complex...), a parameter outside its range, or inputs that do not
        broadcast; one line naming the parameter.

    Examples
    --------
    The classical bore reflected from a wall (lambda = 1): for h2/h1 = 2,
    Fr1^2 = (x - 1)^2 (x + 1) / (2 x) = 3/4.

    >>> import numpy as np
    >>> from shockmodel.constants import GRAVITY
    >>> h1, slope = 0.1, 30.0
    >>> u1 = np.sqrt(0.75 * GRAVITY * h1 * np.cos(np.radians(slope)))
    >>> sol = solve_bore(h1, u1, 0.6, phi2=0.6, slope_deg=slope, rho_p=2500.0, width=0.2)
    >>> round(float(sol.h2 / h1), 12)
    2.0
    """
    inputs = real_inputs(
        {"h1": h1, "u1": u1, "phi1": phi1, "phi2": phi2, "slope_deg": slope_deg, "rho_p": rho_p, "width": width}
    )
    is_xarray(inputs)  # refuses numpy arrays mixed with DataArrays before any check combines them
    check_incoming(inputs["h1"], inputs["u1"], inputs["phi1"], inputs["phi2"])
    check_flow_parameters(inputs["slope_deg"], inputs["rho_p"], inputs["width"], g)
    h2, vn, force, froude = apply_elementwise(
        functools.partial(_solve_kernel, g=float(g)), inputs, ("h2", "vn", "force_jump", "froude")
    )
    return BoreSolution(h2=h2, vn=vn, force=force, froude=froude)


#: CF attributes of the jump residuals.
RESIDUALS = {
    "mass_residual": {"units": "1", "long_name": "relative residual of the mass jump condition"},
    "momentum_residual": {"units": "1", "long_name": "relative residual of the momentum jump condition"},
}


def _residual_kernel(h1, u1, phi1, h2, vn, phi2, slope_deg, g):
    """Relative residuals of the mass and momentum jump conditions on float64 numpy arrays."""
    c = g * np.cos(np.deg2rad(slope_deg))
    inflow = u1 - vn  # no cancellation: u1 > 0 > vn in a bore, vn = 0 without one
    mass = relative_imbalance((phi1, h1, inflow), (phi2, h2, vn))
    momentum = relative_imbalance((phi1, h1, inflow, u1), (0.5, phi1, c, h1, h1), (-0.5, phi2, c, h2, h2))
    return mass, momentum


def jump_residuals(
    h1: RealLike,
    u1: RealLike,
    phi1: RealLike,
    solution: BoreSolution,
    *,
    phi2: RealLike,
    slope_deg: RealLike,
    g: float = GRAVITY,
) -> tuple[Array, Array]:
    """Relative residuals of the mass and momentum jump conditions.

    Each residual is the difference of the two sides of the conservation law
    divided by the sum of the magnitudes of its terms, so a solution exact to
    rounding gives a few times 1e-16.  The terms are summed with a common
    power-of-two scale, so no term under- or overflows, however dilute, thin
    or fast the flow.

    Parameters
    ----------
    h1, u1, phi1 : array_like or xarray.DataArray
        The incoming flow given to :func:`solve_bore` (same checks).
    solution : BoreSolution
        Its result.
    phi2, slope_deg, g
        As given to :func:`solve_bore`.

    Returns
    -------
    mass, momentum : ndarray or xarray.DataArray
        Relative residuals, float64; 0 where the incoming section is empty.

    Raises
    ------
    ValueError
        As :func:`solve_bore`.
    """
    inputs = real_inputs(
        {
            "h1": h1,
            "u1": u1,
            "phi1": phi1,
            "solution.h2": solution.h2,
            "solution.vn": solution.vn,
            "phi2": phi2,
            "slope_deg": slope_deg,
        }
    )
    is_xarray(inputs)
    check_incoming(inputs["h1"], inputs["u1"], inputs["phi1"], inputs["phi2"])
    check_slope_and_gravity(inputs["slope_deg"], g)
    mass, momentum = apply_elementwise(
        functools.partial(_residual_kernel, g=float(g)), inputs, tuple(RESIDUALS), RESIDUALS.__getitem__
    )
    return mass, momentum
