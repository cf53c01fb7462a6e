"""The one compilation setting of the conversion's loops.

Every loop is compiled once per signature by numba and cached on disk (beside
its module, or in numba's user cache where that is not writable), so a process
pays the compilation once per installation, not per case.  Float division
follows IEEE rules (``error_model="numpy"``) instead of checking each divisor:
every divisor in these loops is a validated positive length or count.

``inlined`` is the same setting for the small helpers of a loop's innermost
work, which numba then copies into each caller before compiling it: a call of
a compiled function that takes arrays passes each array's pointer, shape and
strides, which costs as much as the few comparisons it does (measured on the
dead-zone graph: its helpers inlined, together with the joins read from a list
of the contacts instead of a mask, 1.3-1.4x faster).
"""

from __future__ import annotations

from numba import njit

compiled = njit(cache=True, error_model="numpy")
inlined = njit(cache=True, error_model="numpy", inline="always")
