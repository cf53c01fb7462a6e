"""Peak memory of a piece of work, measured the one way the benchmarks share.

tracemalloc sees only Python's allocator, not the arrays that compiled (numba)
loops allocate, so the benchmarks measure the largest resident size instead: of
a fresh process that does the work, less that of one that only imports what it
needs.  ``VmHWM`` (Linux) is reset by exec, unlike ``ru_maxrss``, which a child
inherits from its parent.
"""

from __future__ import annotations

import subprocess
import sys

_SCRIPT = """
{body}
print(next(line for line in open("/proc/self/status") if line.startswith("VmHWM")).split()[1])
"""


def peak_rss_mb(body: str) -> float:
    """Largest resident size (MB) of a fresh Python process running the statements ``body``."""
    out = subprocess.run([sys.executable, "-c", _SCRIPT.format(body=body)], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) / 1024


def conversion_peak_mb(case: str) -> tuple[float, float]:
    """Peak memory of converting a case directory (MB above the imports), and that of the imports."""
    imports = "from coupling.fields.convert import convert_case"
    baseline = peak_rss_mb(imports)
    return peak_rss_mb(f"{imports}\nconvert_case({case!r})") - baseline, baseline
