"""Input checking and numpy/xarray dispatch shared by the shock-model functions.

Every public function of :mod:`shockmodel` accepts, for each numeric input,
real numbers in any form numpy turns into an array (Python and numpy scalars,
lists, tuples, arrays of any integer or floating dtype) or an
:class:`xarray.DataArray` of them, and computes in float64 (:func:`as_real`,
the one dtype rule).  Numpy inputs broadcast by shape (numpy rules); DataArray
inputs broadcast by dimension name.  Mixing an array of dimension one or more
with DataArrays is refused, because there is no name to broadcast it by.
"""

from __future__ import annotations

import functools
import math
import reprlib
from collections.abc import Callable, Mapping

import numpy as np
import numpy.typing as npt
import xarray as xr

from shockmodel.variables import attrs_of

#: What a numeric input may be: anything numpy makes an array of real numbers from, or a DataArray of them.
RealLike = npt.ArrayLike | xr.DataArray
#: A numeric result: a float64 array (or numpy scalar) from numpy inputs, a DataArray from DataArray inputs.
Array = np.ndarray | xr.DataArray | float

#: numpy dtype kinds of real numbers: signed and unsigned integers, floating point.
_REAL_KINDS = "iuf"

#: Elements per block of :func:`evaluate_in_blocks`: a kernel's temporaries then stay in the CPU cache.
BLOCK = 8192

#: Power of two given to a vanishing term by :func:`relative_imbalance`, below that of any float64 product.
_NO_EXPONENT = -(2**20)


def as_real(name: str, value: RealLike) -> np.ndarray | xr.DataArray:
    """Apply the dtype rule of every shock-model input: real numbers, converted to float64.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : array_like or xarray.DataArray
        The input.  Integer and floating-point dtypes of any width are accepted;
        a value beyond the float64 range (from ``numpy.longdouble``) becomes
        +-inf, which the range checks then refuse.

    Returns
    -------
    ndarray or xarray.DataArray
        ``value`` as float64: a DataArray keeps its dimensions, coordinates and
        attributes.

    Raises
    ------
    ValueError
        One line naming ``name``, where ``value`` is not made of real numbers:
        bool, datetime64, timedelta64, complex, str, bytes, None or any other
        object, or a ragged sequence.
    """
    data = value.data if isinstance(value, xr.DataArray) else value
    try:
        dtype = np.asarray(data).dtype
    except ValueError:  # a ragged sequence
        dtype = np.dtype(object)
    if dtype.kind not in _REAL_KINDS:
        given = f"{reprlib.repr(value)} ({type(value).__name__})" if np.isscalar(value) or value is None else None
        raise ValueError(
            f"{name} must be a real number or an array of real numbers; got {given or f'values of dtype {dtype}'}"
        )
    with np.errstate(over="ignore"):  # longdouble beyond the float64 range: +-inf, refused by the range checks
        if isinstance(value, xr.DataArray):
            return value.astype(np.float64, copy=False)
        return np.asarray(data, dtype=np.float64)


def real_inputs(values: Mapping[str, RealLike]) -> dict[str, np.ndarray | xr.DataArray]:
    """Apply :func:`as_real` to named inputs.

    Parameters
    ----------
    values : mapping of str to array_like or xarray.DataArray
        Inputs by parameter name.

    Returns
    -------
    dict
        The same names, the values as float64 arrays or DataArrays.
    """
    return {name: as_real(name, value) for name, value in values.items()}


def as_named(name: str, value: RealLike) -> xr.DataArray:
    """A parameter that broadcasts by dimension name: a real scalar or a DataArray of reals.

    Parameters
    ----------
    name : str
        Parameter name, used in the messages.
    value : scalar or xarray.DataArray
        The parameter (the dtype rule of :func:`as_real` applies).

    Returns
    -------
    xarray.DataArray
        ``value`` as a float64 DataArray (0-d for a scalar).

    Raises
    ------
    ValueError
        For a non-real dtype, or an array of one or more dimensions that is not
        a DataArray (it has no dimension names to broadcast by).
    """
    real = as_real(name, value)
    if isinstance(real, xr.DataArray):
        return real
    if real.ndim != 0:
        raise ValueError(f"{name} must be a scalar or an xarray.DataArray with named dimensions")
    return xr.DataArray(real)


def check_range(
    name: str,
    value: RealLike,
    low: float | None,
    high: float | None,
    *,
    low_open: bool = True,
    high_open: bool = False,
    allow_nan: bool = False,
) -> None:
    """Raise ``ValueError`` naming ``name`` unless every value is real and lies in the interval.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : array_like or xarray.DataArray
        Values to check (the dtype rule of :func:`as_real` applies).
    low, high : float or None
        Bounds of the interval; ``None`` for an unbounded side (infinity itself
        is then refused).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    allow_nan : bool
        Accept NaN entries (they are skipped).
    """
    real = as_real(name, value)
    data = np.asarray(real.data if isinstance(real, xr.DataArray) else real)
    # comparisons with NaN are False: "bad" tests catch NaN only where asked to
    bad = np.zeros(data.shape, dtype=bool) if allow_nan else np.isnan(data)
    if low is not None:
        bad |= (data <= low) if low_open else (data < low)
    if high is not None:
        bad |= (data >= high) if high_open else (data > high)
    if low is None:
        bad |= data == -np.inf
    if high is None:
        bad |= data == np.inf
    if bad.any():
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ValueError(f"{name} must lie in {left}{lo}, {hi}{right}; got {float(data[bad].flat[0])!r}")


def check_slope_and_gravity(slope_deg: RealLike, g: RealLike) -> None:
    """Validate the chute inclination, degrees in (0, 90), and the gravitational acceleration, a scalar > 0.

    Raises ``ValueError`` naming the parameter and its allowed range.

    Parameters
    ----------
    slope_deg : array_like or xarray.DataArray
        Chute inclination, degrees, in (0, 90).
    g : float
        Gravitational acceleration, m s-2, > 0 and finite.

    Raises
    ------
    ValueError
        ``slope_deg`` or ``g`` not made of real numbers or outside its range, or ``g`` not a scalar.
    """
    check_range("slope_deg", slope_deg, 0.0, 90.0, high_open=True)
    check_range("g", g, 0.0, None)
    if np.ndim(g) != 0:
        raise ValueError("g must be a scalar (m s-2)")


def is_xarray(values: Mapping[str, RealLike]) -> bool:
    """Tell whether the inputs are to be handled as xarray objects.

    Raises ``ValueError`` when DataArrays are mixed with arrays of one or more
    dimensions, which cannot be broadcast by name.
    """
    named = [k for k, v in values.items() if isinstance(v, xr.DataArray)]
    if not named:
        return False
    unnamed = [k for k, v in values.items() if not isinstance(v, xr.DataArray) and np.ndim(v) > 0]
    if unnamed:
        raise ValueError(
            f"{', '.join(unnamed)} must be xarray.DataArray (or scalars) when "
            f"{', '.join(named)} are DataArrays: numpy arrays have no dimension names to broadcast by"
        )
    return True


def apply_elementwise(
    func: Callable[..., tuple[np.ndarray, ...]],
    inputs: Mapping[str, np.ndarray | xr.DataArray],
    outputs: tuple[str, ...],
    attrs: Callable[[str], dict[str, str]] = attrs_of,
) -> tuple[Array, ...]:
    """Apply an element-wise numpy kernel to inputs broadcast by shape or by name.

    Parameters
    ----------
    func : callable
        Kernel taking the inputs (as float64 numpy arrays, in the order of
        ``inputs``) and returning one array per name in ``outputs``.
    inputs : mapping of str to ndarray or xarray.DataArray
        Named inputs, as returned by :func:`real_inputs`.
    outputs : tuple of str
        Names of the outputs, used for the attributes of DataArray results.
    attrs : callable
        CF attributes of an output from its name; by default those declared in
        :mod:`shockmodel.variables`.

    Returns
    -------
    tuple
        numpy arrays (numpy inputs) or DataArrays with ``units`` and
        ``long_name`` attributes (xarray inputs).
    """
    names = list(inputs)
    if is_xarray(inputs):
        given = [v if isinstance(v, xr.DataArray) else xr.DataArray(v) for v in inputs.values()]
        try:
            aligned = xr.broadcast(*xr.align(*given, join="exact"))
        except ValueError as err:
            raise ValueError(f"inputs {', '.join(names)} have mismatched dimensions: {err}") from None
        result = func(*(a.data for a in aligned))
        template = aligned[0]
        return tuple(
            xr.DataArray(r, dims=template.dims, coords=template.coords, name=n, attrs=attrs(n))
            for r, n in zip(result, outputs)
        )
    arrays = [np.asarray(v) for v in inputs.values()]
    try:
        np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n}{a.shape}" for n, a in zip(names, arrays))
        raise ValueError(f"inputs have shapes that do not broadcast: {shapes}") from None
    return tuple(func(*arrays))


def broadcast_flat(operands: tuple[npt.ArrayLike, ...]) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast float64 operands and flatten each to one dimension.

    Parameters
    ----------
    operands : tuple of array_like
        The inputs, float64, broadcastable.

    Returns
    -------
    shape : tuple of int
        The broadcast shape.
    views : list of ndarray
        Each operand as a one-dimensional array of the broadcast size: an
        operand of one element as a read-only view of stride 0, any other
        broadcast to the full shape and flattened (a view where numpy can make
        one, else a copy).
    """
    arrays = [np.asarray(a) for a in operands]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    size = math.prod(shape)
    views = [
        np.broadcast_to(a.reshape(-1), (size,)) if a.size == 1 else np.broadcast_to(a, shape).reshape(-1)
        for a in arrays
    ]
    return shape, views


def evaluate_in_blocks(
    block: Callable[[list, list], None], operands: tuple[np.ndarray, ...], *, outputs: int, flow: int
) -> tuple[np.ndarray, ...]:
    """Broadcast float64 operands and fill the outputs block by block.

    Operands of size one stay Python floats; the others are broadcast to the
    full shape and walked through in blocks of :data:`BLOCK` elements, so the
    temporaries of ``block`` stay in the CPU cache.

    Parameters
    ----------
    block : callable
        ``block(inputs, outs)`` fills the list ``outs`` of output blocks from the
        list ``inputs`` of input blocks (arrays or floats, in the order of
        ``operands``).
    operands : tuple of ndarray
        The inputs, float64, broadcastable.
    outputs : int
        Number of outputs.
    flow : int
        The first ``flow`` operands (the incoming flow) are always passed as
        arrays of the block's length.

    Returns
    -------
    tuple of ndarray
        The outputs, of the broadcast shape.
    """
    shape, views = broadcast_flat(operands)
    size = math.prod(shape)
    flat = [float(a.reshape(-1)[0]) if a.size == 1 else view for a, view in zip(operands, views)]
    results = [np.empty(size) for _ in range(outputs)]
    for start in range(0, size, BLOCK):
        stop = min(start + BLOCK, size)
        inputs = [a if isinstance(a, float) else a[start:stop] for a in flat]
        for i in range(flow):
            inputs[i] = np.broadcast_to(inputs[i], (stop - start,))
        block(inputs, [r[start:stop] for r in results])
    return tuple(r.reshape(shape) for r in results)


def relative_imbalance(*terms: tuple) -> np.ndarray:
    """``|sum of the terms| / sum of their magnitudes`` (0 where all vanish), each term a tuple of factors.

    Every factor is split into its mantissa and its power of two
    (:func:`numpy.frexp`) and the terms are summed relative to the largest
    power, so no product under- or overflows however extreme its factors.

    Parameters
    ----------
    *terms : tuple of array_like
        The terms of a balance, each given by its factors.

    Returns
    -------
    ndarray
        The relative imbalance, in [0, 1].
    """
    mantissas, exponents = [], []
    for factors in terms:
        mantissa, exponent = np.frexp(factors[0])
        for factor in factors[1:]:
            m, e = np.frexp(factor)
            mantissa = mantissa * m
            exponent = exponent + e
        mantissas.append(mantissa)
        exponents.append(np.where(mantissa == 0.0, _NO_EXPONENT, exponent))
    top = functools.reduce(np.maximum, exponents)
    scaled = [np.ldexp(m, e - top) for m, e in zip(mantissas, exponents)]
    scale = sum(np.abs(t) for t in scaled)
    return np.abs(sum(scaled)) / np.where(scale > 0.0, scale, 1.0)
