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

``U`` (numpy's ``uint64``) types an index that numba cannot prove
non-negative: one read from an array, or a sum of such an index and a loop
counter.  Numba then leaves out its handling of negative indices (Python's
wraparound: a compare and a select on every access, which also keeps the
compiler from simplifying the loop).  Every index so typed is non-negative and
in range by construction, for every input the checks let through (finite
particle values at most 1e300 in magnitude, a grid of finite length); none is
ever bounds-checked, as before.  Measured on the loops, each against itself
without: kernel pass 1.33-1.34x, thickness 0.99-1.29x, dead zone 1.12-1.17x,
the gathers of the sort 1.08-1.11x.  Not everywhere: the sort's counting
passes ran 1.2-1.4x slower so, and keep numba's indices.
"""

from __future__ import annotations

import numpy as np
from numba import njit

U = np.uint64  # an index known to be non-negative (see above)

compiled = njit(cache=True, error_model="numpy")
inlined = njit(cache=True, error_model="numpy", inline="always")
