"""Which version and commit of the package is running: the one home of what files and ``--version`` report.

The version is the installed distribution's.  The commit is read with ``git``
from the checkout the package is imported from (an editable install or the
source tree), with ``-dirty`` appended when tracked files differ from it; an
installed wheel, or a folder that is not the root of a checkout, has none and
reports ``"unknown"``.
"""

from __future__ import annotations

import functools
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

#: What is reported where a version or commit cannot be known.
UNKNOWN = "unknown"
#: The folder holding the package's modules: the root of the checkout when imported from one.
SOURCE_ROOT = Path(__file__).resolve().parents[1]


@functools.cache
def package_version() -> str:
    """The installed version of ``wallimpact`` (``"unknown"`` when it is imported without being installed)."""
    try:
        return version("wallimpact")
    except PackageNotFoundError:
        return UNKNOWN


@functools.cache
def package_commit(root: Path = SOURCE_ROOT) -> str:
    """The git commit of the checkout at ``root`` (``-dirty`` if tracked files changed), or ``"unknown"``.

    Parameters
    ----------
    root : Path
        The folder the package is imported from; it counts only if it is the
        top of a git work tree with the project's ``pyproject.toml``, so that a
        wheel installed into a virtual environment inside some checkout does
        not report that checkout's commit.

    Returns
    -------
    str
        40 hex digits, maybe followed by ``-dirty``; or ``"unknown"``.
    """
    if not (root / "pyproject.toml").is_file() or not (root / ".git").exists():
        return UNKNOWN
    try:
        top = _git(root, "rev-parse", "--show-toplevel")
        if Path(top).resolve() != root.resolve():
            return UNKNOWN
        commit = _git(root, "rev-parse", "--verify", "HEAD")
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return UNKNOWN
    return f"{commit}-dirty" if dirty else commit


def _git(root: Path, *args: str) -> str:
    done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30, check=True)
    return done.stdout.strip()


def describe() -> str:
    """``wallimpact VERSION (commit COMMIT)``: the package's one-line identity.

    >>> describe().startswith("wallimpact ")
    True
    """
    return f"wallimpact {package_version()} (commit {package_commit()})"
