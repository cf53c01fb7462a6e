r"""The generalised jump: the bore without the seed's four simplifications.

The seed's jump conditions (:mod:`shockmodel.bore`) assume hydrostatic
pressure on both sides (earth-pressure coefficient :math:`k = \sigma_{xx} /
\sigma_{zz} = 1`), plug flow (momentum shape factor :math:`\beta =
\langle u^2\rangle / \langle u\rangle^2 = 1`) and a jump of zero length (no
source).  Here each is a parameter, so the model can be fed with what the DEM
measures.

Derivation
----------
In the chute frame (x along the bed, downslope positive) the incoming flow of
thickness :math:`h_1`, depth-averaged velocity :math:`u_1 > 0`, volume
fraction :math:`\phi_1` and momentum shape factor :math:`\beta_1` meets,
across a jump moving at :math:`v_n`, material at rest of thickness
:math:`h_2` and volume fraction :math:`\phi_2`.  The depth-integrated normal
stress on either side is :math:`\tfrac12 k_i \rho_p \phi_i g h_i^2 \cos\alpha`
(:math:`k_i = 1` is hydrostatic).  Between the two sections lies the jump, of
length :math:`l` along the bed, whose solid fills :math:`\phi_j l (h_1 +
h_2)/2` per unit width (a straight free surface from :math:`h_1` to
:math:`h_2`, mean volume fraction :math:`\phi_j`); its weight along the slope
minus the Coulomb friction :math:`\mu_j` of the bed under it is the source

.. math::

    S = \tfrac12 \rho_p \phi_j g\, l\, (h_1 + h_2)(\sin\alpha - \mu_j \cos\alpha)

per unit width, positive downslope.  Mass and momentum across a control volume
that moves with the jump (the momentum flux through a moving section is
:math:`\rho_p \int \phi u (u - v_n)\,dz = \rho_p \phi_1 h_1 (\beta_1 u_1^2 -
u_1 v_n)`) read

.. math::

    \phi_1 h_1 (u_1 - v_n) = -\phi_2 h_2 v_n, \qquad
    \phi_1 h_1 u_1 (\beta_1 u_1 - v_n) + \tfrac12 k_1 \phi_1 g h_1^2 \cos\alpha + S / \rho_p
        = \tfrac12 k_2 \phi_2 g h_2^2 \cos\alpha .

With :math:`\lambda = \phi_2/\phi_1`, :math:`x = h_2/h_1`, :math:`s = \lambda x
- 1`, :math:`F = Fr_1^2 = u_1^2 / (g h_1 \cos\alpha)` and the source ratio
:math:`q = \phi_j l (\tan\alpha - \mu_j) / (2 \phi_1 h_1)`, mass gives
:math:`v_n = -u_1 / s` and momentum, divided by :math:`\phi_1 g h_1^2
\cos\alpha`,

.. math::

    G(s) = \tfrac12 k_2 \lambda x^2 - q (1 + x) - \tfrac12 k_1 - \beta_1 F - F / s = 0 .

**Exactly one physical root.**  :math:`G \to -\infty` as :math:`s \to 0^+` and
:math:`G \to +\infty` as :math:`s \to \infty`.  If :math:`q \le k_2`,
:math:`dG/ds = (k_2 (1 + s) - q)/\lambda + F/s^2 > 0`: one root.  If :math:`q >
k_2`, the quadratic part of :math:`G` decreases up to :math:`s^* = q/k_2 - 1`
from a negative value at :math:`s = 0`, so :math:`G < 0` on :math:`(0, s^*]`,
and :math:`G` increases beyond: one root, above :math:`s^*`.  So for any
source, of either sign, there is exactly one jump that moves upslope
(:math:`s > 0`).

Well-conditioned unknown
------------------------
As in :mod:`shockmodel.bore`, the unknown is :math:`z = \rho s` with
:math:`\rho = \lambda^{-1/2}`, :math:`\varepsilon = 1 - \rho^2` and
:math:`Q = q / k_2`; :math:`\lambda s\, G \cdot 2\rho^3/k_2` is the cubic

.. math::

    z^3 + 2\rho (1 - Q) z^2
      - \Bigl(\frac{k_1 - k_2}{k_2} + \varepsilon + \frac{2 \beta_1 F}{k_2} + 2 Q (1 + \rho^2)\Bigr) z
      - \frac{2 \rho F}{k_2} = 0 ,

which is :mod:`shockmodel.bore`'s cubic at :math:`k_1 = k_2 = \beta_1 = 1`,
:math:`Q = 0`.  Its first two linear terms are formed together as
:math:`(k_1 \phi_2 - k_2 \phi_1) / (k_2 \phi_2)`, which does not cancel when
:math:`k_1 / k_2` is small against a dilute flow.  Its one positive root lies where the cubic is convex (above
:math:`\max(0, \rho (Q - 1)) > -2\rho(1 - Q)/3`).  To stay in range for any
Froude number and any source it is solved for :math:`w = z/\sigma`,
:math:`\sigma = \max(1, Fr_1, Q)`, whose cubic has coefficients of order one
at most (a negative :math:`Q`, a jump held back by friction, makes the root
small, :math:`z \approx \rho F / (k_2 |Q| (1 + \rho^2))`, and is left
unscaled); no coefficient forms :math:`F` when :math:`Fr_1 > 1` (so no
overflow up to the largest accepted speed) and no strong-bore asymptote is needed.  The
root is found by Newton's method from an upper bound: the lesser of the positive
roots of two quadratics that each leave out one term of the cubic (the cubic
term, exact for a weak jump; the constant term, put back as :math:`c_0/v` at
the root :math:`v` of the first quadratic, exact for a strong one; derivation
in ``_newton_start``).  Where rounding puts it a little below the root, the
first step, taken whatever its sign, lands above it; where it does not hold
(the cubic not convex and increasing there: never seen in the tests) the start
is Cauchy's rule applied to each positive term in turn (the smallest value at
which one positive term outweighs three times every negative term).  From
above, Newton's steps decrease monotonically to the root on the convex branch;
they stop when a step is below 4 ulps (at most :data:`NEWTON_LIMIT` steps; 1.6
on average and 21 at most over the hard cases of the tests and the benchmark's
random inputs, Froude numbers 1e-149 to 1e250, where Cauchy's bound alone took
6.7 on average).  Then :math:`h_2 = h_1 \rho (\rho + z)`, :math:`v_n =
-u_1 \rho / z` (where the linear coefficient is negative, :math:`1/z` is taken
from the cubic as :math:`(z^2 + b_2 z - b_1)/b_0`, a sum of positive terms, so
that a root that underflows still gives the bore speed), and the force of the jump on the dead zone is the downstream
thrust :math:`F_s = \tfrac12 k_2 \rho_p \phi_2 g h_2^2 \cos\alpha\, w =
\tfrac12 k_2 \rho_p g \cos\alpha\, w\, \phi_1 (h_1 (\rho + z))^2`, a product
of positive factors.

**Weak flows: the jump never outruns the downstream characteristic.**  Where
:math:`\lambda k_1 < k_2` (the downstream pressure coefficient outweighs the
compaction) the root of the cubic tends to :math:`s \to 0` as :math:`Fr_1 \to
0` and the Rankine-Hugoniot speed :math:`v_n = -u_1/s` grows as :math:`1/u_1`:
the jump would carry a finite pressure step with a vanishing inflow, at any
speed.  Such a jump is not admissible.  Lax's condition for a shock of the
depth-averaged system (wave speeds :math:`u \pm c`, :math:`c^2 = k g h
\cos\alpha`) moving upslope into material at rest is :math:`u_1 - c_1 > v_n >
-c_2`: information in the dead zone travels upslope at :math:`c_2 = \sqrt{k_2 g
h_2 \cos\alpha}`, and a front faster than that cannot be produced by it.  (The
seed's bore, and every jump with :math:`\lambda k_1 \ge k_2`, meets it: its
:math:`|v_n| / c_2` stays below 1 from Fr 1e-8 to 1e3, see the tests.)  Where
the root gives :math:`|v_n| > c_2`, the front travels at the characteristic
speed instead, :math:`v_n = -c_2`, and mass still balances across it:
:math:`\phi_2 h_2 |v_n| = \phi_1 h_1 (u_1 + |v_n|)`, i.e. :math:`h_2 = h_1
\rho^2 (1 + u_1/|v_n|)`.  With :math:`a = k_2 g h_1 \cos\alpha\,\rho^2`,
:math:`|v_n|^2 = k_2 g h_2 \cos\alpha` becomes :math:`|v_n|^3 = a |v_n| + a u_1`;
in :math:`y = |v_n| / \sqrt a` and :math:`r = u_1 / \sqrt a = Fr_1 \rho^{-1}
k_2^{-1/2}`,

.. math::

    y^3 - y - r = 0 ,

whose one positive root (one sign change) lies in :math:`[1, 1 + r^{1/3}]`,
:math:`y \approx 1 + r/2` for a weak flow.  So the jump speed is bounded,
:math:`|v_n| \to \sqrt{k_2 g h_1 \cos\alpha\, \phi_1/\phi_2}` as :math:`u_1 \to
0`, the compacted incoming layer's characteristic speed, instead of growing
as :math:`1/u_1`.  The switch is continuous: where the Rankine-Hugoniot root
meets :math:`|v_n| = c_2` it satisfies both conditions, so both solutions are
the same jump.  Momentum does not balance across the bounded front (the step
of thrust it cannot carry is left to the dead zone behind it): its
:func:`generalised_jump_residuals` momentum residual is not zero there, its mass
residual is.

Evaluation
----------
One compiled loop (numba, cached on disk) evaluates the jump element by element.
Each chunk of :data:`_CHUNK` inputs is copied into contiguous buffers and
solved without a branch (every case computed, the applicable one picked;
:data:`_LANE_STEPS` Newton steps), so that the loop vectorises; the few
elements whose root still moves after those steps are solved again alone, by
:func:`positive_root`, which takes the same steps and goes on, so the result
does not depend on the chunking.  The numpy kernel this replaced is kept as the
test oracle (``tests/reference/numpy_jump.py``): both agree to 1e-13 relative
wherever the older one solves its jump conditions (``tests/test_jump_compiled.py``).

Inputs without a bore
---------------------
As in :mod:`shockmodel.bore`: where the incoming section carries no mass
(``h1 == 0`` or ``phi1 == 0``) the results are 0 whatever the other inputs.
Where the flow is at rest or moves away from the wall (``u1 <= 0``, or a Froude
number below :data:`shockmodel.bore.FR_AT_REST`) no jump forms and there is no
source: ``vn = 0``, ``h2 = h1 sqrt(k1 phi1 / (k2 phi2))`` (the incoming layer
compacted to ``phi2`` at equal thrust) and ``force`` is the incoming thrust
:math:`\tfrac12 k_1 \rho_p \phi_1 g h_1^2 \cos\alpha\, w`.  Unlike the seed's
bore, this is the limit :math:`u_1 \to 0^+` only where :math:`\lambda k_1 \ge
k_2` and :math:`l = 0`.  A NaN in any input that the jump needs gives NaN
outputs (a NaN thickness, volume fraction or speed of a section with mass:
NaN, as in :mod:`shockmodel.bore`); so does a source ratio :math:`|q|` above :data:`SOURCE_RATIO_MAX`
(1e100: a jump volume that many times the incoming layer's).  As in any
float64 arithmetic, a result smaller than the smallest float64 (the bore speed
of a vanishing flow into a very long jump) underflows to 0 or a subnormal.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit, types

from shockmodel._arrays import (
    Array,
    RealLike,
    apply_elementwise,
    as_real,
    broadcast_flat,
    check_range,
    check_slope_and_gravity,
    is_xarray,
    real_inputs,
    relative_imbalance,
)
from shockmodel.bore import FR_AT_REST, PHI_MAX, RESIDUALS, BoreSolution, check_flow_parameters, check_incoming
from shockmodel.constants import GRAVITY
from shockmodel.variables import JUMP_PARAMETERS

#: Largest earth-pressure coefficient and momentum shape factor accepted.
COEFFICIENT_MAX = 1e3
#: Smallest downstream earth-pressure coefficient accepted (k2 carries the bore: it cannot vanish).
K2_MIN = 1e-3
#: Longest jump accepted, m.
LENGTH_MAX = 1e4
#: Largest Coulomb friction coefficient accepted under the jump (and for the dead zone): tan(89.4 degrees).
FRICTION_MAX = 100.0
#: Largest source ratio q (jump volume against the incoming layer) solved; beyond it the jump is NaN.
SOURCE_RATIO_MAX = 1e100
#: Most Newton steps; a root still moving after them is returned as NaN (never seen in the tests).
NEWTON_LIMIT = 100
_STEP_TOLERANCE = 4.0 * np.finfo(np.float64).eps


#: Options of every compiled function here: those of :mod:`coupling.fields._jit` (which shockmodel, below coupling,
#: cannot import): compiled once and cached on disk, IEEE division (a quotient is NaN or infinite, never an error);
#: the helpers of the lanes are copied into their callers (``inline``), so that the loop over a chunk vectorises.
_compiled = njit(cache=True, error_model="numpy")
_inlined = njit(cache=True, error_model="numpy", inline="always")
#: Any one-dimensional float64 view (contiguous, strided, broadcast with stride 0, read-only): one signature for all.
_IN = types.Array(types.float64, 1, "A", readonly=True)
_OUT = types.Array(types.float64, 1, "C")
#: Elements a chunk: its inputs are copied into contiguous buffers, where the loop over them vectorises.
_CHUNK = 512
#: Newton steps taken in the vectorised pass; an element whose root still moves after them is redone alone.
_LANE_STEPS = 4
_INPUTS = 13


@_compiled
def _upper_bound(c2: float, c1: float, c0: float) -> float:
    """Upper bound of the positive root of ``w^3 + c2 w^2 - c1 w - c0``, c0 > 0: Cauchy's rule per positive term."""
    n2 = max(-c2, 0.0)
    n1 = max(c1, 0.0)
    bound = max(max(3.0 * n2, np.sqrt(3.0 * n1)), np.cbrt(3.0 * c0))
    if c2 > 0.0:  # then w^3 + c2 w^2 >= c2 w^2 outweighs 2 x each of -c1 w, -c0
        bound = min(bound, max(2.0 * n1 / c2, np.sqrt(2.0 * c0 / c2)))
    if c2 >= 0.0 and c1 < 0.0:  # then -c0 is the only negative term
        bound = min(bound, c0 / -c1)
    return bound


@_inlined
def _quadratic_root(b: float, c: float) -> float:
    """Positive root of ``v^2 + b v - c``, c > 0, without cancellation."""
    s = np.sqrt(b * b + 4.0 * c)
    return 2.0 * c / (b + s) if b >= 0.0 else 0.5 * (s - b)


@_inlined
def _newton_start(c2: float, c1: float, c0: float) -> tuple[float, bool]:
    """Start of Newton's method on ``p(w) = w^3 + c2 w^2 - c1 w - c0`` from two quadratics, and whether it holds.

    Without ``w^3``: the positive root ``v`` of ``c2 v^2 - c1 v - c0`` (c2 > 0)
    has ``p(v) = v^3 > 0``.  Without ``c0``: the positive root ``v`` of ``v^2 +
    c2 v - c1`` (c1 > 0) has ``p(v) = -c0 < 0``, and the positive root ``u`` of
    ``u^2 + c2 u - c1 - c0 / v`` has ``p(u) = c0 (u / v - 1) > 0``.  Where
    ``p > 0`` the root is passed, so the least of the two is an upper bound
    (``c2 <= 0`` needs ``Q >= 1`` and then ``c1 > 0``: one always applies); both
    are exact to leading order in the limits (a weak jump: ``c0`` and ``w``
    small; a strong one: ``c0 / w`` small).  Rounding may put it a little
    below the root; it holds wherever ``p`` is convex and increasing there
    (then a Newton step from it lands at or above the root).
    """
    w = np.inf
    if c2 > 0.0:
        w = _quadratic_root(-c1 / c2, c0 / c2)
    if c1 > 0.0:
        w = min(w, _quadratic_root(c2, c1 + c0 / _quadratic_root(c2, c1)))
    return w, bool(np.isfinite(w) and 3.0 * w + c2 > 0.0 and (3.0 * w + 2.0 * c2) * w - c1 > 0.0)


@_inlined
def _newton_step(w: float, c2: float, c1: float, c0: float, first: bool) -> tuple[float, bool]:
    """One Newton step on ``w^3 + c2 w^2 - c1 w - c0``, and whether the root still moves (the step's size > 4 ulps).

    From above the steps are >= 0 until rounding, and a negative one is not
    taken; the first step is taken whatever its sign (from a start that
    rounding put below the root, it lands above).
    """
    step = (((w + c2) * w - c1) * w - c0) / ((3.0 * w + 2.0 * c2) * w - c1)
    moving = bool((abs(step) if first else step) > _STEP_TOLERANCE * w)
    return (w - step if step > 0.0 or first else w), moving


@_compiled
def positive_root(c2: float, c1: float, c0: float) -> float:
    """Positive root ``w`` of ``w^3 + c2 w^2 - c1 w - c0 = 0`` where it is unique and on the convex branch.

    Compiled (numba), for compiled callers.  Newton's method from the bound
    of :func:`_newton_start`, or from Cauchy's bound where that does not hold.

    Parameters
    ----------
    c2, c1 : float
        Coefficients, any sign.
    c0 : float
        Coefficient, > 0.

    Returns
    -------
    float
        The root to a few ulps, NaN where a coefficient is NaN or Newton's
        method has not stopped after :data:`NEWTON_LIMIT` steps.
    """
    if np.isnan(c2) or np.isnan(c1) or np.isnan(c0):
        return np.nan
    w, holds = _newton_start(c2, c1, c0)
    if not holds:
        w = _upper_bound(c2, c1, c0)
        if not np.isfinite(w):
            return np.nan
    for k in range(NEWTON_LIMIT):
        w, moving = _newton_step(w, c2, c1, c0, k == 0)
        if not moving:
            return w
    return np.nan


@_inlined
def _root(c2: float, c1: float, c0: float, alone: bool) -> tuple[float, bool]:
    """The positive root and whether it is final: by :func:`positive_root` (``alone``), else by
    :data:`_LANE_STEPS` steps from :func:`_newton_start` without a branch (not final where it still moves)."""
    if alone:
        return positive_root(c2, c1, c0), True
    w, active = _newton_start(c2, c1, c0)
    final = active
    for k in range(_LANE_STEPS):
        stepped, moving = _newton_step(w, c2, c1, c0, k == 0)
        w = stepped if active else w
        active = active and moving
    return w, final and not active


@_inlined
def _source_ratio(h1: float, phi1: float, length: float, phi_jump: float, drag: float) -> float:
    """The source ratio ``q`` (module docstring), NaN beyond :data:`SOURCE_RATIO_MAX`."""
    q = 0.5 * (phi_jump / phi1) * (length / h1) * drag  # beyond float64 the ratio is inf: NaN by the documented rule
    q = 0.0 if length == 0.0 or drag == 0.0 else q  # no source, however dilute or thin the flow
    return np.nan if abs(q) > SOURCE_RATIO_MAX else q


@_inlined
def _coefficients(phi1, phi2, fr, beta1, k1, k2, q):
    """``rho, sigma, 1 / sigma, c2, c1, c0`` of the cubic in ``w = z / sigma`` (module docstring)."""
    rho = np.sqrt(phi1) / np.sqrt(phi2)
    big_q = q / k2
    sigma = max(fr, 1.0)
    sigma = big_q if big_q > sigma or np.isnan(big_q) else sigma  # a source that holds the jump back: no scaling by it
    inv = 1.0 / sigma
    fr_scaled = fr * inv  # Fr / sigma <= 1
    c2 = 2.0 * rho * (inv - big_q * inv)
    # k1 / k2 - rho^2, formed without cancelling 1 against 1 - eps
    constant = (k1 * phi2 - k2 * phi1) / (k2 * phi2) * inv + 2.0 * (big_q * inv) * (1.0 + rho * rho)
    c1 = constant * inv + (2.0 * beta1 / k2) * (fr_scaled * fr_scaled)
    c0 = (2.0 * rho / k2) * (fr_scaled * fr_scaled) * inv
    return rho, sigma, inv, c2, c1, c0


@_inlined
def _jump(h1, u1, phi1, phi2, g_cos, fr, beta1, k1, k2, q, alone):
    """``h2, vn, h2 / rho`` and whether final, of a flow with ``h1, u1, phi1 > 0`` and source ratio ``q``."""
    rho, sigma, inv, c2, c1, c0 = _coefficients(phi1, phi2, fr, beta1, k1, k2, q)
    w, final = _root(c2, c1, c0, alone)
    thick = h1 * (rho + sigma * w)  # h2 / rho
    h2 = rho * thick
    # vn = -u1 rho / z; where c1 < 0 the root can underflow (a weak flow into a jump held back by friction), and
    # 1/z = (w^2 + c2 w - c1) / (sigma c0) from the cubic itself, a sum of positive terms there (c1 < 0 needs Q < 1/2):
    # vn = -(k2/2) (z^2 + b2 z - b1) g cos h1 / u1, with sigma = max(1, Fr) there
    held = -(0.5 * k2) * (((w + c2) * w - c1) * sigma) * sigma * (g_cos * h1 / u1)
    vn = held if c1 < 0.0 else -(u1 * inv) * rho / w
    # the jump at the downstream characteristic speed (module docstring, "Weak flows"), where this one outruns it
    scale = np.sqrt(k2 * g_cos) * (np.sqrt(h1) * rho)  # sqrt(k2 g cos h1 phi1 / phi2)
    r = u1 / scale
    y, final_y = _root(0.0, 1.0, r, alone)  # y^3 - y - r = 0
    fast = -vn > np.sqrt(k2 * g_cos) * np.sqrt(h2)  # (NaN: not)
    thick_c = h1 * rho * (1.0 + r / y)
    if fast:
        return rho * thick_c, -scale * y, thick_c, final_y and final
    return h2, vn, thick, final


@_inlined
def _point(h1, u1, phi1, phi2, g_cos, drag, rho_p, width, beta1, k1, k2, length, phi_jump, alone):
    """``h2, vn, force, froude`` of one input by the rules of the module docstring, and whether final.

    ``drag = tan(slope) - mu_jump``.  Every value is computed, then the
    applicable one picked, so that the loop over a chunk has no branch.
    """
    empty = h1 == 0.0 or phi1 == 0.0  # no mass: 0 whatever u1 is
    fr = 0.0 if empty else u1 / (np.sqrt(h1) * np.sqrt(g_cos))
    froude = np.nan if np.isnan(h1) or np.isnan(phi1) else fr
    q = _source_ratio(h1, phi1, length, phi_jump, drag)
    h2, vn, thick, final = _jump(h1, u1, phi1, phi2, g_cos, fr, beta1, k1, k2, q, alone)
    if empty:
        return 0.0, 0.0, 0.0, froude, True
    if fr >= FR_AT_REST:  # a jump forms (NaN: not)
        return h2, vn, (0.5 * rho_p * width) * k2 * (g_cos * thick) * thick * phi1, froude, final
    if np.isnan(u1) or np.isnan(h1) or np.isnan(phi1):  # a section with mass and no velocity, as solve_bore
        return np.nan, np.nan, np.nan, froude, True
    h2 = h1 * (np.sqrt(k1 * phi1) / np.sqrt(k2 * phi2))  # no jump: the incoming layer compacted at equal thrust
    return h2, 0.0, (0.5 * rho_p * width) * k1 * (g_cos * h1) * h1 * phi1, froude, True


@_inlined
def _point_at(arrays, i, alone):
    """:func:`_point` of element ``i`` of the inputs (a tuple of arrays, in its order)."""
    h1, u1, phi1, phi2, g_cos, drag, rho_p, width, beta1, k1, k2, length, phi_jump = arrays
    return _point(
        h1[i], u1[i], phi1[i], phi2[i], g_cos[i], drag[i], rho_p[i], width[i], beta1[i], k1[i], k2[i], length[i],
        phi_jump[i], alone,
    )  # fmt: skip


@_compiled
def _lanes(buffers, n, h2, vn, force, froude, final):
    """:func:`_point` of the first ``n`` elements of contiguous buffers (a loop that vectorises)."""
    for i in range(n):
        h2[i], vn[i], force[i], froude[i], final[i] = _point_at(buffers, i, False)


@njit(types.void(types.UniTuple(_IN, _INPUTS), *(_OUT,) * 4), cache=True, error_model="numpy")
def _jump_loop(inputs, h2, vn, force, froude):
    """Fill ``h2, vn, force, froude`` from the inputs of :func:`_point`, views of their length, chunk by chunk.

    Each chunk's inputs are copied into contiguous rows and solved by
    :func:`_lanes`; an element whose root is not final there is solved again
    alone, by :func:`positive_root`, which takes the same steps and goes on.
    """
    rows = np.empty((_INPUTS, _CHUNK))
    buffers = (rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6], rows[7], rows[8], rows[9], rows[10],
               rows[11], rows[12])  # fmt: skip
    final = np.empty(_CHUNK, dtype=np.bool_)
    for start in range(0, h2.size, _CHUNK):
        stop = min(start + _CHUNK, h2.size)
        for k in range(_INPUTS):
            source = inputs[k]
            for i in range(start, stop):
                rows[k, i - start] = source[i]
        _lanes(buffers, stop - start, h2[start:stop], vn[start:stop], force[start:stop], froude[start:stop], final)
        for i in range(start, stop):
            if not final[i - start]:
                h2[i], vn[i], force[i], froude[i], _ = _point_at(inputs, i, True)


def _jump_kernel(h1, u1, phi1, phi2, slope_deg, rho_p, width, beta1, k1, k2, length, phi_jump, mu_jump, *, g):
    """Broadcasting evaluation of the generalised jump on float64 numpy arrays, by one compiled loop."""
    alpha = np.deg2rad(slope_deg)
    g_cos = g * np.cos(alpha)
    drag = np.tan(alpha) - mu_jump
    shape, flat = broadcast_flat((h1, u1, phi1, phi2, g_cos, drag, rho_p, width, beta1, k1, k2, length, phi_jump))
    outputs = tuple(np.empty(flat[0].size) for _ in range(4))
    _jump_loop(tuple(flat), *outputs)
    return tuple(out.reshape(shape) for out in outputs)


def check_jump_parameters(
    beta1: RealLike, k1: RealLike, k2: RealLike, jump_length: RealLike, phi_jump: RealLike, mu_jump: RealLike
) -> None:
    """Validate the parameters of the generalised jump.

    Raises ``ValueError`` naming the first offending parameter and its allowed
    range; NaN entries are accepted (their jumps are NaN).

    Parameters
    ----------
    beta1 : array_like or xarray.DataArray
        Momentum shape factor of the incoming flow, in [1, :data:`COEFFICIENT_MAX`].
    k1 : array_like or xarray.DataArray
        Upstream earth-pressure coefficient, in [0, :data:`COEFFICIENT_MAX`].
    k2 : array_like or xarray.DataArray
        Downstream earth-pressure coefficient, in [:data:`K2_MIN`, :data:`COEFFICIENT_MAX`].
    jump_length : array_like or xarray.DataArray
        Length of the jump along the bed, m, in [0, :data:`LENGTH_MAX`].
    phi_jump : array_like or xarray.DataArray
        Mean solid volume fraction inside the jump, in (0, :data:`~shockmodel.bore.PHI_MAX`].
    mu_jump : array_like or xarray.DataArray
        Coulomb friction coefficient of the bed under the jump, in [0, :data:`FRICTION_MAX`].

    Raises
    ------
    ValueError
        A parameter not made of real numbers or outside its range; one line naming it.
    """
    check_range("beta1", beta1, 1.0, COEFFICIENT_MAX, low_open=False, allow_nan=True)
    check_range("k1", k1, 0.0, COEFFICIENT_MAX, low_open=False, allow_nan=True)
    check_range("k2", k2, K2_MIN, COEFFICIENT_MAX, low_open=False, allow_nan=True)
    check_range("jump_length", jump_length, 0.0, LENGTH_MAX, low_open=False, allow_nan=True)
    check_range("phi_jump", phi_jump, 0.0, PHI_MAX, allow_nan=True)
    check_range("mu_jump", mu_jump, 0.0, FRICTION_MAX, low_open=False, allow_nan=True)


def _jump_parameters(phi1, phi2, beta1, k1, k2, jump_length, phi_jump, mu_jump) -> dict[str, RealLike]:
    """The generalised jump's parameters by name, in the kernels' order; ``phi_jump`` by default ``(phi1 + phi2)/2``."""
    if phi_jump is None:
        phi_jump = (as_real("phi1", phi1) + as_real("phi2", phi2)) / 2.0
    return dict(zip(JUMP_PARAMETERS, (beta1, k1, k2, jump_length, phi_jump, mu_jump), strict=True))


def solve_jump(
    h1: RealLike,
    u1: RealLike,
    phi1: RealLike,
    *,
    phi2: RealLike,
    slope_deg: RealLike,
    rho_p: RealLike,
    width: RealLike,
    beta1: RealLike = 1.0,
    k1: RealLike = 1.0,
    k2: RealLike = 1.0,
    jump_length: RealLike = 0.0,
    phi_jump: RealLike | None = None,
    mu_jump: RealLike | None = None,
    g: float = GRAVITY,
) -> BoreSolution:
    """Solve the generalised jump conditions (pressure coefficients, shape factor, finite length).

    Inputs broadcast as in :func:`shockmodel.solve_bore` (by shape for numpy,
    by dimension name for :class:`xarray.DataArray`), computed in float64.
    With ``beta1 = k1 = k2 = 1`` and ``jump_length = 0`` the result is
    :func:`shockmodel.solve_bore`'s to rounding.  (Long because of its 14
    parameters and their documentation; the work is in the compiled loop.)

    Parameters
    ----------
    h1, u1, phi1, phi2, slope_deg, rho_p, width
        As :func:`shockmodel.solve_bore`.
    beta1 : array_like or xarray.DataArray
        Momentum shape factor of the incoming flow, <u^2>/<u>^2, in [1, 1e3].
    k1, k2 : array_like or xarray.DataArray
        Earth-pressure coefficients sigma_xx / sigma_zz (depth-integrated)
        upstream, in [0, 1e3], and downstream, in [1e-3, 1e3].
    jump_length : array_like or xarray.DataArray
        Length l of the jump along the bed, m, in [0, 1e4].
    phi_jump : array_like or xarray.DataArray, optional
        Mean solid volume fraction inside the jump, in (0, 0.74]; by default
        ``(phi1 + phi2) / 2``.
    mu_jump : array_like or xarray.DataArray, optional
        Coulomb friction coefficient of the bed under the jump, in [0, 100]
        (:data:`FRICTION_MAX`); needed where ``jump_length > 0``.
    g : float
        Gravitational acceleration, m/s2, > 0.

    Returns
    -------
    BoreSolution
        ``h2`` (m), ``vn`` (m/s), ``force`` (F_s, the downstream thrust, N)
        and ``froude``, float64; inputs without a jump follow the rules of the
        module docstring.

    Raises
    ------
    ValueError
        An input that is not made of real numbers, a parameter outside its
        range, ``mu_jump`` missing for a jump of finite length, or inputs that
        do not broadcast; one line naming the parameter.

    Examples
    --------
    A hydrostatic bore of zero length is the seed's bore:

    >>> from shockmodel import solve_bore
    >>> kw = dict(phi2=0.6, slope_deg=35.0, rho_p=2500.0, width=0.2)
    >>> a, b = solve_jump(0.05, 2.0, 0.5, **kw), solve_bore(0.05, 2.0, 0.5, **kw)
    >>> abs(float(a.h2 / b.h2) - 1.0) < 1e-14
    True
    """
    if mu_jump is None:
        if np.any(np.asarray(as_real("jump_length", jump_length)) > 0.0):
            raise ValueError("mu_jump must be given (>= 0) for a jump of finite length (jump_length > 0)")
        mu_jump = 0.0
    flow = {"h1": h1, "u1": u1, "phi1": phi1, "phi2": phi2, "slope_deg": slope_deg, "rho_p": rho_p, "width": width}
    jump = _jump_parameters(phi1, phi2, beta1, k1, k2, jump_length, phi_jump, mu_jump)
    inputs = real_inputs(flow | jump)
    is_xarray(inputs)
    check_incoming(inputs["h1"], inputs["u1"], inputs["phi1"], inputs["phi2"])
    check_flow_parameters(inputs["slope_deg"], inputs["rho_p"], inputs["width"], g)
    check_jump_parameters(*(inputs[n] for n in jump))
    h2, vn, force, froude = apply_elementwise(
        functools.partial(_jump_kernel, g=float(g)), inputs, ("h2", "vn", "force_jump", "froude")
    )
    return BoreSolution(h2=h2, vn=vn, force=force, froude=froude)


def _residual_kernel(h1, u1, phi1, h2, vn, phi2, slope_deg, beta1, k1, k2, length, phi_jump, mu_jump, g):
    """Relative residuals of the generalised mass and momentum jump conditions."""
    alpha = np.deg2rad(slope_deg)
    c = g * np.cos(alpha)
    drive = c * (np.tan(alpha) - mu_jump)  # g (sin - mu cos), rounded as the solver rounds it
    inflow = u1 - vn
    mass = relative_imbalance((phi1, h1, inflow), (phi2, h2, vn))
    momentum = relative_imbalance(
        (phi1, h1, beta1 * u1 - vn, u1),
        (0.5 * k1, phi1, c, h1, h1),
        (-0.5 * k2, phi2, c, h2, h2),
        (0.5 * phi_jump, length, h1 + h2, drive),
    )
    return mass, momentum


def generalised_jump_residuals(
    h1: RealLike,
    u1: RealLike,
    phi1: RealLike,
    solution: BoreSolution,
    *,
    phi2: RealLike,
    slope_deg: RealLike,
    beta1: RealLike = 1.0,
    k1: RealLike = 1.0,
    k2: RealLike = 1.0,
    jump_length: RealLike = 0.0,
    phi_jump: RealLike | None = None,
    mu_jump: RealLike = 0.0,
    g: float = GRAVITY,
) -> tuple[Array, Array]:
    """Relative residuals of the generalised mass and momentum jump conditions.

    As :func:`shockmodel.jump_residuals`, with the momentum condition of
    :func:`solve_jump` (its terms summed with a common power-of-two scale);
    meaningful where a jump forms (``u1 > 0``).

    Parameters
    ----------
    h1, u1, phi1 : array_like or xarray.DataArray
        The incoming flow given to :func:`solve_jump`.
    solution : BoreSolution
        Its result.
    phi2, slope_deg, beta1, k1, k2, jump_length, phi_jump, mu_jump, g
        As given to :func:`solve_jump`.

    Returns
    -------
    mass, momentum : ndarray or xarray.DataArray
        Relative residuals, float64.

    Raises
    ------
    ValueError
        As :func:`solve_jump`.
    """
    flow = {"h1": h1, "u1": u1, "phi1": phi1, "solution.h2": solution.h2, "solution.vn": solution.vn}
    jump = _jump_parameters(phi1, phi2, beta1, k1, k2, jump_length, phi_jump, mu_jump)
    inputs = real_inputs(flow | {"phi2": phi2, "slope_deg": slope_deg} | jump)
    is_xarray(inputs)
    check_incoming(inputs["h1"], inputs["u1"], inputs["phi1"], inputs["phi2"])
    check_slope_and_gravity(inputs["slope_deg"], g)
    check_jump_parameters(*(inputs[n] for n in jump))
    mass, momentum = apply_elementwise(
        functools.partial(_residual_kernel, g=float(g)), inputs, tuple(RESIDUALS), RESIDUALS.__getitem__
    )
    return mass, momentum


#: Relative tolerance of :func:`at_characteristic`: a bounded jump's speed equals ``c2`` to rounding.
CHARACTERISTIC_RTOL = 1e-9


def at_characteristic(h2, vn, k2, slope_deg, g: float = GRAVITY):
    """Where a jump travels at the downstream characteristic speed: the bound of weak flows (module docstring).

    A jump whose Rankine-Hugoniot root would outrun ``c2 = sqrt(k2 g cos(a) h2)`` travels at ``c2``; every other
    jump is slower (``|vn| < c2``).  So the bound held where ``|vn| >= c2 (1 - CHARACTERISTIC_RTOL)``.

    Parameters
    ----------
    h2, vn : array_like or xarray.DataArray
        A jump's height (m) and speed (m/s, negative upslope), as :func:`solve_jump` returns them.
    k2 : float or array_like
        The downstream pressure coefficient the jump was solved with.
    slope_deg : float or array_like
        Slope, degrees.
    g : float
        Gravitational acceleration, m/s2.

    Returns
    -------
    bool array or xarray.DataArray
        True where the bound held; False where the jump is slower, and where ``h2`` is 0 or NaN.
    """
    c2 = np.sqrt(k2 * (g * np.cos(np.deg2rad(slope_deg))) * h2)
    return (h2 > 0) & (np.abs(vn) >= c2 * (1.0 - CHARACTERISTIC_RTOL))
