"""What a conversion loads of the compiled loops, after :func:`coupling.fields.convert.load_compiled_loops`.

Each check runs in a fresh interpreter, where nothing is loaded yet: the loader
must leave the conversion nothing to load or compile (a numba dispatcher gains a
signature each time it loads or compiles one).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import json, sys
from numba.core.registry import CPUDispatcher
from coupling.dem.casedir import CaseDirectory
from coupling.fields import _coarse_loops, _stress_loops, _text_loops, deadzone
from coupling.fields.convert import convert_case, load_compiled_loops

def signatures():
    modules = (_coarse_loops, _stress_loops, _text_loops, deadzone)
    return {
        f"{m.__name__}.{name}": len(d.signatures)
        for m in modules
        for name, d in vars(m).items()
        if isinstance(d, CPUDispatcher)
    }

case = sys.argv[1]
load_compiled_loops(CaseDirectory(case).scene())
before = signatures()
convert_case(case)
after = signatures()
print(json.dumps({"loaded": before, "added": {k: after[k] - before[k] for k in after if after[k] != before[k]}}))
"""


def loads_of_conversion(case: Path) -> dict[str, dict[str, int]]:
    """The signatures each dispatcher holds after the loader (``loaded``) and those the conversion added."""
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}  # this tree
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(case)], capture_output=True, text=True, timeout=600, env=env
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])
