"""Input checking and numpy/xarray dispatch shared by the shock-model functions.

Every public function of :mod:`shockmodel` accepts scalars, numpy arrays or
:class:`xarray.DataArray` objects.  Numpy inputs broadcast by shape (numpy
rules); DataArray inputs broadcast by dimension name.  Mixing an ``ndarray`` of
dimension one or more with DataArrays is refused, because there is no name to
broadcast it by.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import xarray as xr

from shockmodel.variables import attrs_of

Array = np.ndarray | xr.DataArray | float


def check_range(
    name: str,
    value: Array,
    low: float | None,
    high: float | None,
    *,
    low_open: bool = True,
    high_open: bool = False,
    allow_nan: bool = False,
) -> None:
    """Raise ``ValueError`` naming ``name`` unless every value lies in the interval.

    Parameters
    ----------
    name : str
        Parameter name, used in the message.
    value : array_like or xarray.DataArray
        Values to check.
    low, high : float or None
        Bounds of the interval; ``None`` for an unbounded side (infinity itself
        is then refused).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    allow_nan : bool
        Accept NaN entries (they are skipped).
    """
    data = np.asarray(value.data if isinstance(value, xr.DataArray) else value, dtype=float)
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


def is_xarray(values: Mapping[str, Array]) -> bool:
    """Tell whether the inputs are to be handled as xarray objects.

    Raises ``ValueError`` when DataArrays are mixed with numpy arrays of one or
    more dimensions, which cannot be broadcast by name.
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
    inputs: Mapping[str, Array],
    outputs: tuple[str, ...],
) -> tuple[Array, ...]:
    """Apply an element-wise numpy kernel to inputs broadcast by shape or by name.

    Parameters
    ----------
    func : callable
        Kernel taking the inputs (as numpy arrays, in the order of ``inputs``)
        and returning one array per name in ``outputs``.
    inputs : mapping of str to array_like or xarray.DataArray
        Named inputs.
    outputs : tuple of str
        Names of the outputs, used for the CF attributes of DataArray results.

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
            xr.DataArray(r, dims=template.dims, coords=template.coords, name=n, attrs=attrs_of(n))
            for r, n in zip(result, outputs)
        )
    arrays = [np.asarray(v, dtype=float) for v in inputs.values()]
    try:
        np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n}{a.shape}" for n, a in zip(names, arrays))
        raise ValueError(f"inputs have shapes that do not broadcast: {shapes}") from None
    return tuple(func(*arrays))
