"""The one compilation setting of the conversion's loops.

Every loop is compiled once per signature by numba and cached on disk (beside
its module, or in numba's user cache where that is not writable), so a process
pays the compilation once per installation, not per case.  Float division
follows IEEE rules (``error_model="numpy"``) instead of checking each divisor:
every divisor in these loops is a validated positive length or count.
"""

from __future__ import annotations

from numba import njit

compiled = njit(cache=True, error_model="numpy")
