"""File operations that never leave a half-written file behind.

A file is written under a temporary name beside it (:func:`temporary_path`)
and renamed onto its final name when complete.  The temporary name has a
shape of its own (``.<name>.wallimpact-tmp.<host>.<pid><suffix>``), so that the
leftovers of a killed writer can be recognised (:func:`is_temporary`) and no
file of a user's is ever taken for one.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path

_TEMPORARY = re.compile(r"^\.(?P<stem>.+)\.wallimpact-tmp\.(?P<host>[^/]+)\.(?P<pid>\d+)(?P<suffix>\.[^./]+)?$")


def temporary_path(path: str | Path) -> Path:
    """The temporary name of ``path`` for this process and host (its suffix kept, for writers that need it)."""
    path = Path(path)
    return path.with_name(f".{path.stem}.wallimpact-tmp.{os.uname().nodename}.{os.getpid()}{path.suffix}")


def is_temporary(path: str | Path) -> bool:
    """Whether ``path`` has the shape of a :func:`temporary_path` (of any host and process).

    >>> is_temporary(temporary_path("fields.nc")), is_temporary(".draft.tmp"), is_temporary(".thesis.v2.2024.tmp")
    (True, False, False)
    """
    return _TEMPORARY.match(os.path.basename(path)) is not None


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The temporary name is unique per process and host, so writers on a shared
    filesystem do not collide; on an exception it is removed and ``path`` is
    left as it was.

    Parameters
    ----------
    path : str or Path
        The final file.

    Yields
    ------
    Path
        Where to write.  Its suffix is that of ``path``, so writers that choose
        the format by extension keep working.
    """
    path = Path(path)
    tmp = temporary_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
