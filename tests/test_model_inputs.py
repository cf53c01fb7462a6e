"""Hostile inputs to every public function of the shock model: dtypes, array-likes, the extremes of the range.

Each function takes, for every numeric input, real numbers in any form numpy
makes an array of (or a DataArray of them), computes in float64 with the same
result as float64 input, and refuses anything else (bool, datetime64,
timedelta64, str, bytes, None, complex, objects, ragged sequences) with one
line naming the input.  The bore is finite and exact over the documented
range, down to the smallest subnormal ``phi1``.
"""

import re
from decimal import Decimal, localcontext

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from shockmodel import (
    BoreSolution,
    hydrodynamic_force,
    hydrostatic_force,
    jump_residuals,
    solve_bore,
    wall_force_history,
)
from shockmodel.constants import GRAVITY as G
from shockmodel.surge import incoming_surge

PHI2 = 0.6
RHO, WIDTH, SLOPE = 2500.0, 0.2, 35.0
TINY = np.finfo(float).tiny  # smallest normal float64
SUBNORMAL = float(np.nextafter(0.0, 1.0))  # 5e-324
TIMES = np.linspace(0.0, 1.0, 11)


# ---------------------------------------------------------------------------
# every public function, called from a dict of named inputs


def _solve(v):
    return solve_bore(
        v["h1"],
        v["u1"],
        v["phi1"],
        phi2=v["phi2"],
        slope_deg=v["slope_deg"],
        rho_p=v["rho_p"],
        width=v["width"],
        g=v["g"],
    )


BORE = {
    "h1": [0.05, 0.1],
    "u1": [2.0, 3.0],
    "phi1": [0.5, 0.55],
    "phi2": PHI2,
    "slope_deg": 40.0,
    "rho_p": RHO,
    "width": WIDTH,
    "g": G,
}
_BORE_SOLUTION = _solve(BORE)


def _residuals(v):
    solution = BoreSolution(h2=v["solution.h2"], vn=v["solution.vn"], force=0.0, froude=0.0)
    return jump_residuals(v["h1"], v["u1"], v["phi1"], solution, phi2=v["phi2"], slope_deg=v["slope_deg"], g=v["g"])


def _hydrostatic(v):
    return hydrostatic_force(v["h"], v["rho_bulk"], slope_deg=v["slope_deg"], width=v["width"], k=v["k"], g=v["g"])


def _hydrodynamic(v):
    return hydrodynamic_force(v["h"], v["u"], v["rho_bulk"], width=v["width"], c_d=v["c_d"])


HISTORY_PARAMETERS = ("phi_dz", "mu_dz", "c_dz", "h_plus", "m_tot", "slope_deg", "rho_p", "width")


def _history(v):
    incoming = xr.Dataset(
        {name: ("time", np.asarray(v[f"incoming {name}"])) for name in ("h1", "u1", "phi1")},
        coords={"time": np.asarray(v["incoming time"])},  # xarray would read a tuple as (dims, data)
    )
    params = {name: v[name] for name in (*HISTORY_PARAMETERS, "g", "k_hydrostatic", "c_hydrodynamic")}
    return wall_force_history(incoming, **params)


SURGE_PARAMETERS = ("m_tot", "slope_deg", "rho_p", "width", "phi1", "travel", "mu_bed", "rise_time")


def _surge(v):
    return incoming_surge(v["time"], **{name: v[name] for name in (*SURGE_PARAMETERS, "g")})


_PULSE = np.sin(np.pi * TIMES) ** 2
#: function -> (call, base inputs, the inputs that take arrays (the others: scalars or DataArrays))
FUNCTIONS = {
    "solve_bore": (_solve, BORE, ("h1", "u1", "phi1", "phi2", "slope_deg", "rho_p", "width")),
    "jump_residuals": (
        _residuals,
        {
            **{k: BORE[k] for k in ("h1", "u1", "phi1", "phi2", "slope_deg", "g")},
            "solution.h2": list(_BORE_SOLUTION.h2),
            "solution.vn": list(_BORE_SOLUTION.vn),
        },
        ("h1", "u1", "phi1", "phi2", "slope_deg", "solution.h2", "solution.vn"),
    ),
    "hydrostatic_force": (
        _hydrostatic,
        {"h": [0.05, 0.1], "rho_bulk": [1200.0, 1500.0], "slope_deg": 40.0, "width": WIDTH, "k": 2.5, "g": G},
        ("h", "rho_bulk", "slope_deg", "width", "k"),
    ),
    "hydrodynamic_force": (
        _hydrodynamic,
        {"h": [0.05, 0.1], "u": [2.0, 3.0], "rho_bulk": [1200.0, 1500.0], "width": WIDTH, "c_d": 1.5},
        ("h", "u", "rho_bulk", "width", "c_d"),
    ),
    "wall_force_history": (
        _history,
        {
            "incoming h1": list(0.05 * _PULSE),
            "incoming u1": list(1.0 + 2.0 * _PULSE),
            "incoming phi1": list(0.5 * _PULSE),
            "incoming time": list(TIMES),
            "phi_dz": PHI2,
            "mu_dz": 0.45,
            "c_dz": 0.5,
            "h_plus": 0.03,
            "m_tot": 3.0,
            "slope_deg": 40.0,
            "rho_p": RHO,
            "width": WIDTH,
            "g": G,
            "k_hydrostatic": 2.5,
            "c_hydrodynamic": 1.5,
        },
        ("incoming h1", "incoming u1", "incoming phi1", "incoming time"),
    ),
    "incoming_surge": (
        _surge,
        {
            "time": list(TIMES),
            "m_tot": 3.0,
            "slope_deg": 40.0,
            "rho_p": RHO,
            "width": WIDTH,
            "phi1": 0.5,
            "travel": 2.0,
            "mu_bed": 0.4,
            "rise_time": 0.3,
            "g": G,
        },
        ("time",),
    ),
}

#: valid whole-number values, for the integer dtypes (inputs without one, such as a volume fraction, are skipped)
WHOLE = {
    "h1": [0, 1],
    "u1": [2, 3],
    "phi1": [0, 0],
    "slope_deg": 40,
    "rho_p": 2500,
    "width": 1,
    "g": 10,
    "solution.h2": [0, 2],
    "solution.vn": [0, 0],
    "h": [0, 2],
    "rho_bulk": [1200, 1500],
    "u": [2, 3],
    "k": 2,
    "c_d": 1,
    "incoming h1": list(range(11)),
    "incoming u1": list(range(1, 12)),
    "incoming phi1": [0] * 11,
    "incoming time": list(range(11)),
    "time": list(range(11)),
    "mu_dz": 0,
    "c_dz": 1,
    "h_plus": 0,
    "m_tot": 3,
    "k_hydrostatic": 2,
    "c_hydrodynamic": 1,
    "travel": 2,
    "mu_bed": 0,
    "rise_time": 1,
}

#: inputs of the same name without a valid whole-number value in this function
NOT_WHOLE = {("incoming_surge", "phi1")}

ARRAY_FORMS = {
    "list": lambda x: np.atleast_1d(x).tolist(),
    "tuple": lambda x: tuple(np.atleast_1d(x).tolist()),
    "float32": lambda x: np.asarray(x, np.float32),
    "float16": lambda x: np.asarray(x, np.float16),
    "longdouble": lambda x: np.asarray(x, np.longdouble),
    "int64": lambda x: np.asarray(x, np.int64),
    "uint16": lambda x: np.asarray(x, np.uint16),
    "int32 list": lambda x: np.atleast_1d(np.asarray(x, np.int32)).tolist(),
}
SCALAR_FORMS = {
    "python int": int,
    "float32": np.float32,
    "float16": np.float16,
    "int32": np.int32,
    "uint16": np.uint16,
    "0-d float32 array": lambda x: np.array(x, np.float32),
    "float32 DataArray": lambda x: xr.DataArray(np.float32(x)),
}
INTEGER_FORMS = {"python int", "int64", "uint16", "int32 list", "int32"}


def _as_float64(value):
    """The float64 equivalent of an input in another form."""
    if isinstance(value, xr.DataArray):
        return value.astype(np.float64)
    return np.asarray(value, dtype=np.float64)


def _form_cases():
    for function, (_, base, array_inputs) in FUNCTIONS.items():
        for name in base:
            forms = ARRAY_FORMS if name in array_inputs else SCALAR_FORMS
            for form in forms:
                if name == "g" and "DataArray" in form:
                    continue  # g is a plain scalar
                if form in INTEGER_FORMS and (name not in WHOLE or (function, name) in NOT_WHOLE):
                    continue
                if (name, form) == ("incoming time", "float16"):
                    continue  # pandas makes no float16 index (it warns and casts)
                yield pytest.param(function, name, form, id=f"{function}-{name}-{form}")


def _arrays_of(result):
    """The numeric arrays of a result: a BoreSolution's fields, a tuple's members, a Dataset's variables."""
    if isinstance(result, BoreSolution):
        return [result.h2, result.vn, result.force, result.froude]
    if isinstance(result, xr.Dataset):
        return [result[name] for name in result.variables]
    return list(result) if isinstance(result, tuple) else [result]


def _assert_same_float64(result, expected):
    if isinstance(result, xr.Dataset):
        xr.testing.assert_identical(result, expected)
    for r, e in zip(_arrays_of(result), _arrays_of(expected), strict=True):
        assert np.asarray(r).dtype == np.float64
        np.testing.assert_array_equal(r, e)


@pytest.mark.parametrize(("function", "name", "form"), list(_form_cases()))
def test_every_input_in_every_real_form_gives_the_float64_result(function, name, form):
    call, base, array_inputs = FUNCTIONS[function]
    forms = ARRAY_FORMS if name in array_inputs else SCALAR_FORMS
    value = WHOLE[name] if form in INTEGER_FORMS else base[name]
    given_value = forms[form](value)
    result = call({**base, name: given_value})
    expected = call({**base, name: _as_float64(given_value)})
    _assert_same_float64(result, expected)


def test_list_volume_fractions_from_the_review():
    # the reproduction of the review: list phi1, phi2 raised a TypeError while a list h1 worked
    sol = solve_bore(
        h1=[0.1, 0.2], u1=[1.0, 2.0], phi1=[0.5, 0.5], phi2=[0.6, 0.6], slope_deg=40, rho_p=2500, width=0.2
    )
    ref = solve_bore(
        h1=np.array([0.1, 0.2]),
        u1=np.array([1.0, 2.0]),
        phi1=np.array([0.5, 0.5]),
        phi2=np.array([0.6, 0.6]),
        slope_deg=40.0,
        rho_p=2500.0,
        width=0.2,
    )
    for field in ("h2", "vn", "force", "froude"):
        np.testing.assert_array_equal(getattr(sol, field), getattr(ref, field))
    mass, momentum = jump_residuals([0.1, 0.2], [1.0, 2.0], [0.5, 0.5], sol, phi2=[0.6, 0.6], slope_deg=40)
    assert np.max(mass) < 1e-15 and np.max(momentum) < 1e-15


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.int64, np.uint8])
def test_narrow_dtypes_everywhere_compute_silently_in_float64(dtype):
    # the review's float32 input warned "overflow encountered in cast" (U_MAX = 1e100 cast to float32);
    # the suite turns warnings into errors
    whole = np.dtype(dtype).kind != "f"
    values = {
        "h1": [1, 2],
        "u1": [3, 4],
        "phi1": [0, 0] if whole else [0.25, 0.5],
        "phi2": 0.5,
        "slope_deg": 40,
        "rho_p": 250,
        "width": 1 if whole else 0.25,
    }
    given = {k: np.asarray(v, np.float64 if k == "phi2" and whole else dtype) for k, v in values.items()}
    sol = _solve({**given, "g": G})
    ref = _solve({**{k: v.astype(np.float64) for k, v in given.items()}, "g": G})
    _assert_same_float64(sol, ref)
    mass, momentum = jump_residuals(given["h1"], given["u1"], given["phi1"], sol, phi2=given["phi2"], slope_deg=40)
    assert np.max(mass) < 1e-15 and np.max(momentum) < 1e-15


def test_dataarrays_of_narrow_dtypes_give_the_float64_dataarrays():
    h1 = xr.DataArray(np.array([0.05, 0.1], np.float32), dims="case", attrs={"units": "m"})
    u1 = xr.DataArray(np.array([2, 3], np.int16), dims="case")
    slope = xr.DataArray(np.array([30, 45], np.uint8), dims="slope")
    sol = solve_bore(h1, u1, np.float32(0.5), phi2=0.6, slope_deg=slope, rho_p=np.int32(2500), width=np.float16(0.25))
    ref = solve_bore(
        h1.astype(float),
        u1.astype(float),
        float(np.float32(0.5)),
        phi2=0.6,
        slope_deg=slope.astype(float),
        rho_p=2500.0,
        width=0.25,
    )
    for field in ("h2", "vn", "force", "froude"):
        assert getattr(sol, field).dtype == np.float64
        xr.testing.assert_identical(getattr(sol, field), getattr(ref, field))
    assert h1.dtype == np.float32  # the caller's data is left alone


def test_longdouble_beyond_float64_is_refused_by_the_range_check_without_a_warning():
    with pytest.raises(ValueError, match=r"^h1 must lie in \[0, inf\]; got inf$"):
        solve_bore(np.longdouble("1e400"), 1.0, 0.5, phi2=PHI2, slope_deg=SLOPE, rho_p=RHO, width=WIDTH)


# ---------------------------------------------------------------------------
# refused dtypes: one line naming the input

N = TIMES.size
REFUSED = {
    "bool": True,
    "numpy bool": np.bool_(False),
    "bool array": np.array([True, False]),
    "datetime64": np.datetime64("2020-01-01"),
    "datetime64 array": np.array(["2020-01-01", "2020-01-02"], dtype="datetime64[D]"),
    "timedelta64": np.timedelta64(1, "s"),
    "str": "0.1",
    "str list": ["0.1", "0.2"],
    "bytes": b"0.1",
    "None": None,
    "None in a list": [0.1, None],
    "complex": 0.1 + 0j,
    "complex array": np.array([0.1 + 0j, 0.2 + 0j]),
    "object": object(),
    "ragged": [[0.1], [0.1, 0.2]],
    "bool DataArray": xr.DataArray([True, False], dims="case"),
    "datetime64 DataArray": xr.DataArray(np.array(["2020-01-01"], dtype="datetime64[ns]"), dims="case"),
}
#: the refused values as time series: the incoming variables, the time coordinate, the surge's time
REFUSED_SERIES = {
    "bool": np.arange(N) % 2 == 0,
    "datetime64": np.datetime64("2020-01-01") + np.arange(N),
    "timedelta64": np.arange(N) * np.timedelta64(1, "s"),
    "str": np.array([f"{t:.1f}" for t in TIMES]),
    "bytes": np.array([b"0"] * N),
    "None": np.full(N, None),
    "complex": TIMES + 0j,
    "object": np.array([*TIMES[:-1], Decimal(1)], dtype=object),
}
SERIES = {"incoming h1", "incoming u1", "incoming phi1", "incoming time", "time"}


def _refusal_cases():
    for function, (_, base, _arrays) in FUNCTIONS.items():
        for name in base:
            table = REFUSED_SERIES if name in SERIES else REFUSED
            for kind in table:
                yield pytest.param(function, name, kind, id=f"{function}-{name}-{kind}")


@pytest.mark.parametrize(("function", "name", "kind"), list(_refusal_cases()))
def test_every_input_refuses_what_is_not_a_real_number_in_one_line(function, name, kind):
    call, base, _arrays = FUNCTIONS[function]
    bad = (REFUSED_SERIES if name in SERIES else REFUSED)[kind]
    with pytest.raises(
        ValueError, match=rf"^{re.escape(name)} must be a real number or an array of real numbers; got "
    ) as err:
        call({**base, name: bad})
    assert "\n" not in str(err.value)


def test_a_datetime_is_no_longer_taken_for_a_thickness():
    # the review's datetime64 h1 gave h2 = 16 683 m
    with pytest.raises(
        ValueError, match=r"^h1 must be a real number .* got np\.datetime64\('2020-01-01'\) \(datetime64\)$"
    ):
        solve_bore(np.datetime64("2020-01-01"), 1.0, 0.5, phi2=PHI2, slope_deg=SLOPE, rho_p=RHO, width=WIDTH)


# ---------------------------------------------------------------------------
# the extremes of the documented range: phi1 down to the smallest subnormal


def _solve_tiny(h1, u1, phi1, slope=SLOPE):
    return solve_bore(h1, u1, phi1, phi2=PHI2, slope_deg=slope, rho_p=RHO, width=WIDTH)


def _g_cos(slope=SLOPE):
    return G * np.cos(np.radians(slope))


def _rho(phi1):
    return np.sqrt(phi1) / np.sqrt(PHI2)


def test_the_review_phi1_of_1e_300_gives_a_bore_that_conserves_mass_and_momentum():
    for u1 in (1e-3, 1.0, 100.0, 1e4):  # 100 m/s gave NaN
        sol = _solve_tiny(0.1, u1, 1e-300)
        assert all(np.isfinite(getattr(sol, f)) for f in ("h2", "vn", "force", "froude"))
        mass, momentum = jump_residuals(0.1, u1, 1e-300, sol, phi2=PHI2, slope_deg=SLOPE)
        assert mass < 1e-12 and momentum < 1e-12


DILUTE_PHI1 = [SUBNORMAL, 1e-320, 1e-310, 3e-309, 1e-300, 1e-250, 1e-200]
#: (h1, log10 Fr range): Froude numbers up to 1e199 need h1 = 1e-200 (u1 <= 1e100 m/s)
DILUTE_FLOWS = [(1e-200, (100, 199)), (1e-12, (-8, 99)), (0.1, (-8, 99)), (10.0, (-8, 99))]


@pytest.mark.parametrize("phi1", DILUTE_PHI1)
@pytest.mark.parametrize(("h1", "log_fr"), DILUTE_FLOWS)
def test_dilute_flow_has_the_exact_dilute_limit(phi1, h1, log_fr):
    # rho = sqrt(phi1/phi2) <= 1e-100: z = sqrt(1 + 2 Fr^2) (1 + O(rho)), so to rounding
    # h2 = h1 rho sqrt(1 + 2 Fr^2), vn = -u1 rho / sqrt(1 + 2 Fr^2), F_s = rho_p phi1 h1 w (u1^2 + g' h1 / 2)
    fr = np.logspace(*log_fr, 200)
    u1 = fr * np.sqrt(_g_cos() * h1)
    assert np.all(u1 <= 1e100)
    sol = _solve_tiny(h1, u1, phi1)
    root = np.hypot(1.0, np.sqrt(2.0) * fr)  # sqrt(1 + 2 Fr^2) without overflow
    rho = _rho(phi1)
    np.testing.assert_allclose(sol.h2, h1 * (rho * root), rtol=4e-15)
    np.testing.assert_allclose(sol.vn, -(u1 / root) * rho, rtol=4e-15)
    force = (u1 * u1 + 0.5 * _g_cos() * h1) * (RHO * WIDTH) * h1 * phi1
    np.testing.assert_allclose(sol.force, force, rtol=4e-15, atol=20 * SUBNORMAL)  # a subnormal force keeps few bits
    np.testing.assert_allclose(sol.froude, fr, rtol=2e-15)
    assert np.all(sol.h2 >= TINY) and np.all(-sol.vn >= TINY)
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=SLOPE)
    assert np.max(mass) < 1e-12 and np.max(momentum) < 1e-12


def _exact_bore(phi1, y, h1):
    """The incoming speed and the bore (h2, vn) of compression y = rho (1 + s) = x / rho > 1, to rounding.

    With z = y - rho the cubic gives the Froude number: 2 Fr^2 (z + rho) = z (z^2 + 2 rho z - eps),
    eps = (phi2 - phi1) / phi2 as the solver forms it; then h2 = h1 rho y and vn = -u1 rho / z.
    """
    rho = _rho(phi1)
    z = y - rho
    eps = (PHI2 - phi1) / PHI2
    u1 = np.sqrt(z * (z * (z + 2 * rho) - eps) / (2 * y)) * np.sqrt(_g_cos() * h1)
    return u1, h1 * (rho * y), -(u1 / z) * rho


def _in_range(u1, h2, vn):
    """Whether the exact bore lies in the normal float64 range, with u1 <= 1e100 m/s."""
    return TINY <= h2 and TINY <= -vn and u1 <= 1e100


EXACT_CASES = [
    (phi1, y, h1)
    for phi1 in [SUBNORMAL, 1e-300, 1e-200, 1e-100, 1e-20, 1e-3, 0.3]
    for y in [1.5, 3.0, 1e3, 1e8, 1e60]
    for h1 in [1e-200, 1e-12, 0.1, 10.0]
    if _in_range(*_exact_bore(phi1, y, h1))
]


@pytest.mark.parametrize(("phi1", "y", "h1"), EXACT_CASES)
def test_bore_from_the_exact_inverse_at_any_dilution(phi1, y, h1):
    u1, h2, vn = _exact_bore(phi1, y, h1)
    sol = _solve_tiny(h1, u1, phi1)
    assert sol.h2 == pytest.approx(h2, rel=1e-12)
    assert sol.vn == pytest.approx(vn, rel=1e-12)
    thrust = (h2 * (0.5 * RHO * PHI2 * _g_cos() * WIDTH)) * h2  # F_s equals the bore's hydrostatic thrust
    if thrust >= TINY:  # (a subnormal force keeps too few bits to compare)
        assert sol.force == pytest.approx(thrust, rel=1e-12)
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=SLOPE)
    assert mass < 1e-12 and momentum < 1e-12


@pytest.mark.parametrize("phi1", [SUBNORMAL, 1e-310, 1e-300, 1e-160, 0.3])
def test_flow_at_rest_compacts_exactly_at_any_dilution(phi1):
    # no bore: h2 = h1 sqrt(phi1/phi2), against 40-digit decimal arithmetic (exact for a subnormal phi1)
    h1 = 0.1
    sol = _solve_tiny(h1, np.array([0.0, -2.0, 1e-200]), phi1)
    with localcontext() as ctx:
        ctx.prec = 40
        exact = float(Decimal(h1) * (Decimal(phi1) / Decimal(PHI2)).sqrt())
    np.testing.assert_allclose(sol.h2, exact, rtol=1e-15)
    np.testing.assert_array_equal(sol.vn, 0.0)
    slow = _solve_tiny(h1, 1e-8 * np.sqrt(_g_cos() * h1), phi1)
    assert slow.h2 == pytest.approx(exact, rel=1e-12)  # the bore tends to the flow at rest


@settings(max_examples=300, deadline=None)
@given(
    log_phi1=st.floats(np.log10(SUBNORMAL), np.log10(PHI2)),
    log_h1=st.floats(-12, 1),
    log_fr=st.floats(-8, 99),
    slope=st.floats(0.1, 89.9),
)
def test_random_dilutions_satisfy_the_jump_conditions(log_phi1, log_h1, log_fr, slope):
    phi1, h1 = min(max(10.0**log_phi1, SUBNORMAL), PHI2), 10.0**log_h1
    u1 = min(10.0**log_fr * np.sqrt(_g_cos(slope) * h1), 1e100)
    sol = _solve_tiny(h1, u1, phi1, slope)
    assert sol.h2 >= TINY and -sol.vn >= TINY  # the whole bore is in the normal float64 range here
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=slope)
    assert mass < 1e-12 and momentum < 1e-12


def test_never_nan_over_the_whole_documented_range():
    # phi1 from the smallest subnormal to phi2, h1 from 1e-200 to 10 m, Fr from 1e-149 to 1e250 (u1 <= 1e100 m/s):
    # finite everywhere; a result below the float64 range underflows (to 0 or a subnormal), never to NaN
    phi1 = np.concatenate([DILUTE_PHI1, PHI2 * np.logspace(-150, 0, 16)])
    fr, phi1, h1 = np.meshgrid(np.logspace(-149, 250, 134), phi1, [1e-200, 1e-100, 1e-12, 0.1, 10.0], indexing="ij")
    u1 = np.minimum(fr * np.sqrt(_g_cos() * h1), 1e100)
    sol = _solve_tiny(h1, u1, phi1)
    for field in ("h2", "vn", "force", "froude"):
        assert np.all(np.isfinite(getattr(sol, field))), field
    assert np.all(sol.vn <= 0) and np.all(sol.h2 >= 0) and np.all(sol.force >= 0)
    normal = (sol.h2 >= TINY) & (-sol.vn >= TINY)
    assert normal.mean() > 0.9
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=SLOPE)
    assert np.max(np.where(normal, mass, 0.0)) < 1e-12 and np.max(np.where(normal, momentum, 0.0)) < 1e-12


def test_residuals_of_a_bore_whose_terms_underflow_are_still_exact():
    # phi1 h1 u1 is 1e-318 (subnormal) here: the residuals scale the terms by powers of two before summing
    h1, phi1 = 1e-12, 1e-300
    u1 = 2.0 * np.sqrt(_g_cos() * h1)
    sol = _solve_tiny(h1, u1, phi1)
    assert phi1 * h1 * u1 < TINY
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=SLOPE)
    assert mass < 1e-15 and momentum < 1e-15
    wrong = BoreSolution(h2=sol.h2 * (1 + 1e-6), vn=sol.vn, force=sol.force, froude=sol.froude)
    mass, momentum = jump_residuals(h1, u1, phi1, wrong, phi2=PHI2, slope_deg=SLOPE)
    # mass: 1e-6 / (2 + 1e-6); momentum: the bore's thrust grows by 2e-6 and is half the scale
    assert mass == pytest.approx(0.5e-6, rel=1e-5) and momentum == pytest.approx(1e-6, rel=1e-5)
