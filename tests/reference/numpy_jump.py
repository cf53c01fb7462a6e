"""The numpy implementation of the generalised jump's kernel, frozen as the test oracle.

This is :func:`shockmodel.solve_jump`'s kernel as it stood before it was
compiled (commit 8aba7f2): vectorised numpy over blocks of
:data:`shockmodel._arrays.BLOCK` elements, masks for the inputs without a jump
and for the jumps bounded by the downstream characteristic, Newton's method on
the shrinking set of roots still moving.  It is kept, unchanged but for its
imports and its entry point :func:`solve_jump`, only so that the compiled path
can be tested against it on dense grids (``tests/test_jump_compiled.py``) and
timed against it (``benchmarks/bench_bore.py``).  Nothing in the package
imports it.
"""

from __future__ import annotations

import functools

import numpy as np

from shockmodel._arrays import apply_elementwise, evaluate_in_blocks, real_inputs
from shockmodel.bore import FR_AT_REST, BoreSolution
from shockmodel.constants import GRAVITY
from shockmodel.jump import SOURCE_RATIO_MAX, _jump_parameters

NEWTON_LIMIT = 100
_STEP_TOLERANCE = 4.0 * np.finfo(np.float64).eps


def _upper_bound(c2: np.ndarray, c1: np.ndarray, c0: np.ndarray) -> np.ndarray:
    """Upper bound of the positive root of ``w^3 + c2 w^2 - c1 w - c0``, c0 > 0: Cauchy's rule per positive term."""
    n2 = np.maximum(-c2, 0.0)
    n1 = np.maximum(c1, 0.0)
    bound = np.maximum(np.maximum(3.0 * n2, np.sqrt(3.0 * n1)), np.cbrt(3.0 * c0))
    quadratic = c2 > 0.0  # then w^3 + c2 w^2 >= c2 w^2 outweighs 2 x each of -c1 w, -c0
    if quadratic.any():
        safe = np.where(quadratic, c2, 1.0)
        by_c2 = np.maximum(2.0 * n1 / safe, np.sqrt(2.0 * c0 / safe))
        bound = np.where(quadratic, np.minimum(bound, by_c2), bound)
    linear = (c2 >= 0.0) & (c1 < 0.0)  # then -c0 is the only negative term
    if linear.any():
        bound = np.where(linear, np.minimum(bound, c0 / np.where(linear, -c1, 1.0)), bound)
    return bound


def positive_root(c2: np.ndarray, c1: np.ndarray, c0: np.ndarray) -> np.ndarray:
    """Positive root ``w`` of ``w^3 + c2 w^2 - c1 w - c0 = 0`` where it is unique and on the convex branch.

    Parameters
    ----------
    c2, c1 : ndarray
        Coefficients, any sign.
    c0 : ndarray
        Coefficient, > 0.

    Returns
    -------
    ndarray
        The root to a few ulps, NaN where a coefficient is NaN or Newton's
        method has not stopped after :data:`NEWTON_LIMIT` steps.
    """
    w = _upper_bound(c2, c1, c0)
    active = np.isfinite(w)
    w[~active] = np.nan
    for _ in range(NEWTON_LIMIT):
        if not active.any():
            break
        wa, b2, b1, b0 = w[active], c2[active], c1[active], c0[active]
        value = ((wa + b2) * wa - b1) * wa - b0
        slope = (3.0 * wa + 2.0 * b2) * wa - b1
        step = value / slope
        moving = step > _STEP_TOLERANCE * wa  # from above the steps are >= 0 until rounding
        w[active] = np.where(step > 0.0, wa - step, wa)
        active[active] = moving
    w[active] = np.nan
    return w


def _jump_values(h1, u1, phi1, phi2, rho_p, width, g_cos, fr, beta1, k1, k2, length, phi_jump, drag):
    """``h2, vn, force`` of flows with ``h1, u1, phi1 > 0``; ``drag = tan(slope) - mu_jump``."""
    with np.errstate(over="ignore", invalid="ignore"):  # beyond float64 the ratio is inf: NaN by the documented rule
        q = 0.5 * (phi_jump / phi1) * (length / h1) * drag
    q[(length == 0.0) | (drag == 0.0)] = 0.0  # no source, however dilute or thin the flow
    q[np.abs(q) > SOURCE_RATIO_MAX] = np.nan
    rho = np.sqrt(phi1) / np.sqrt(phi2)
    big_q = q / k2
    sigma = np.maximum(np.maximum(1.0, fr), big_q)  # a source that holds the jump back keeps z small: no scaling by it
    inv = 1.0 / sigma
    fr_scaled = fr * inv  # Fr / sigma <= 1
    c2 = 2.0 * rho * (inv - big_q * inv)
    # k1 / k2 - rho^2, formed without cancelling 1 against 1 - eps
    constant = (k1 * phi2 - k2 * phi1) / (k2 * phi2) * inv + 2.0 * (big_q * inv) * (1.0 + rho * rho)
    c1 = constant * inv + (2.0 * beta1 / k2) * (fr_scaled * fr_scaled)
    c0 = (2.0 * rho / k2) * (fr_scaled * fr_scaled) * inv
    with np.errstate(invalid="ignore"):  # NaN coefficients (NaN inputs) stay NaN, silently
        w = positive_root(c2, c1, c0)
    z = sigma * w
    thick = h1 * (rho + z)  # h2 / rho
    h2 = rho * thick
    # vn = -u1 rho / z; where c1 < 0 the root can underflow (a weak flow into a jump held back by friction), and
    # 1/z = (w^2 + c2 w - c1) / (sigma c0) from the cubic itself, a sum of positive terms there (c1 < 0 needs Q < 1/2)
    held = c1 < 0.0
    vn = np.divide(-(u1 * inv) * rho, w, out=np.empty_like(w), where=~held)
    if held.any():  # vn = -(k2/2) (z^2 + b2 z - b1) g cos h1 / u1, with sigma = max(1, Fr) there
        wh, sh = w[held], sigma[held]
        vn[held] = (
            -(0.5 * k2[held]) * (((wh + c2[held]) * wh - c1[held]) * sh) * sh * (g_cos[held] * h1[held] / u1[held])
        )
    fast = -vn > np.sqrt(k2 * g_cos) * np.sqrt(h2)  # outruns the downstream characteristic (NaN: not)
    if fast.any():
        h2[fast], vn[fast], thick[fast] = _characteristic_jump(h1[fast], u1[fast], rho[fast], k2[fast], g_cos[fast])
    force = (0.5 * rho_p * width) * k2 * (g_cos * thick) * thick * phi1
    return h2, vn, force


def _characteristic_jump(h1, u1, rho, k2, g_cos):
    """``h2, vn, h2 / rho`` of a jump at the downstream characteristic speed (module docstring, "Weak flows")."""
    scale = np.sqrt(k2 * g_cos) * (np.sqrt(h1) * rho)  # sqrt(k2 g cos h1 phi1 / phi2)
    r = u1 / scale
    y = positive_root(np.zeros_like(r), np.ones_like(r), r)  # y^3 - y - r = 0
    thick = h1 * rho * (1.0 + r / y)
    return rho * thick, -scale * y, thick


def _no_jump_values(h1, phi1, phi2, rho_p, width, g_cos, k1, k2):
    """``h2, vn, force`` where no jump forms (see the module docstring)."""
    h2 = h1 * (np.sqrt(k1 * phi1) / np.sqrt(k2 * phi2))
    force = (0.5 * rho_p * width) * k1 * (g_cos * h1) * h1 * phi1
    return h2, np.zeros_like(h2), force


def _jump_block(inputs, outputs, g):
    """Fill ``h2, vn, force, froude`` from one block of inputs (order of :func:`solve_jump`'s kernel)."""
    h1, u1, phi1, phi2, slope_deg, rho_p, width, beta1, k1, k2, length, phi_jump, mu_jump = inputs
    alpha = np.deg2rad(slope_deg)
    g_cos = g * np.cos(alpha)
    empty = (h1 == 0.0) | (phi1 == 0.0)
    fr = np.divide(u1, np.sqrt(h1) * np.sqrt(g_cos), out=np.zeros_like(h1), where=~empty)
    drag = np.tan(alpha) - mu_jump
    bore = (fr >= FR_AT_REST) & ~empty
    rest = ~bore & ~empty
    full = [np.broadcast_to(a, h1.shape) for a in (h1, u1, phi1, phi2, rho_p, width, g_cos, fr)]
    h1b, u1b, phi1b, phi2b, rho_pb, widthb, g_cosb, _ = full
    jump = [np.broadcast_to(a, h1.shape) for a in (beta1, k1, k2, length, phi_jump, drag)]
    h2, vn, force, froude = outputs
    froude[:] = np.where(np.isnan(h1) | np.isnan(phi1), np.nan, fr)
    h2[empty], vn[empty], force[empty] = 0.0, 0.0, 0.0
    if bore.any():
        picked = [a[bore] for a in (*full, *jump)]
        h2[bore], vn[bore], force[bore] = _jump_values(*picked)
    if rest.any():
        picked = [a[rest] for a in (h1b, phi1b, phi2b, rho_pb, widthb, g_cosb, jump[1], jump[2])]
        h2[rest], vn[rest], force[rest] = _no_jump_values(*picked)
        undefined = np.isnan(u1b[rest]) | np.isnan(h1b[rest]) | np.isnan(phi1b[rest])  # as solve_bore
        for out in (h2, vn, force):
            part = out[rest]
            part[undefined] = np.nan
            out[rest] = part


def _jump_kernel(*operands, g):
    """Blocked, broadcasting evaluation of the generalised jump on float64 numpy arrays."""
    return evaluate_in_blocks(functools.partial(_jump_block, g=g), operands, outputs=4, flow=3)


def solve_jump(
    h1,
    u1,
    phi1,
    *,
    phi2,
    slope_deg,
    rho_p,
    width,
    beta1=1.0,
    k1=1.0,
    k2=1.0,
    jump_length=0.0,
    phi_jump=None,
    mu_jump=0.0,
    g=GRAVITY,
) -> BoreSolution:
    """:func:`shockmodel.solve_jump` by this kernel, for inputs that pass its checks (none are made here)."""
    flow = {"h1": h1, "u1": u1, "phi1": phi1, "phi2": phi2, "slope_deg": slope_deg, "rho_p": rho_p, "width": width}
    jump = _jump_parameters(phi1, phi2, beta1, k1, k2, jump_length, phi_jump, mu_jump)
    h2, vn, force, froude = apply_elementwise(
        functools.partial(_jump_kernel, g=float(g)), real_inputs(flow | jump), ("h2", "vn", "force_jump", "froude")
    )
    return BoreSolution(h2=h2, vn=vn, force=force, froude=froude)
