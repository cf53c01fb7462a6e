"""A campaign's output directory: owned (a marker), locked (one run at a time), cleaned only of its own leftovers.

* **Owned.**  A campaign writes ``.wallimpact-campaign`` when it creates its
  output directory.  It refuses a path that is a file, and a non-empty
  directory that holds anything but a campaign's own entries (an output made
  before the marker existed, holding only those, is adopted): a campaign never
  writes into, or cleans, a folder it did not make.
* **Locked.**  A run holds an exclusive lock (``fcntl.lockf`` on
  ``.wallimpact-lock``, which works across the nodes of a shared filesystem that
  supports POSIX locks) from before its first case to its end; a second run on
  the same output refuses at once, saying who holds it, or waits for it.
* **Cleaned of its own leftovers only.**  The temporary files a killed run left
  (:func:`coupling.atomic.is_temporary`) are removed from the output directory
  itself and from the case directories of this campaign, not recursively
  elsewhere.
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import json
import logging
import os
import socket
from collections.abc import Iterator
from pathlib import Path

from coupling.atomic import atomic_output, is_temporary
from coupling.campaign.assemble import CAMPAIGN_FILE, FORCES_FIGURE, PEAKS_FIGURE
from coupling.campaign.config import Campaign
from coupling.campaign.ledger import LEDGER_FILE

log = logging.getLogger(__name__)

MARKER = ".wallimpact-campaign"
LOCK = ".wallimpact-lock"
#: What a campaign's output directory may hold (besides temporaries of these).
ENTRIES = frozenset({MARKER, LOCK, "cases", LEDGER_FILE, CAMPAIGN_FILE, FORCES_FIGURE, PEAKS_FIGURE})
#: Folders inside a case directory where the case's files are written.
CASE_FOLDERS = ("", "meshes", "post")


class OutputError(ValueError):
    """The output directory cannot be used by this campaign; the message is one line."""


def claim(campaign: Campaign) -> Path:
    """Create the campaign's output directory, or check that an existing one is this campaign's.

    An existing directory is this campaign's when its marker names the
    campaign; without a marker it is adopted only if it is empty, or holds
    ``cases/`` and a ledger and nothing but a campaign's own entries (an output
    made before markers existed).  Links are never followed or adopted.

    Raises
    ------
    OutputError
        The path is a file or a link, another campaign's output, or a non-empty
        directory that is not a campaign output.
    """
    output = campaign.output
    if output.is_symlink():
        raise OutputError(f"campaign.output {output} is a link: give the directory itself")
    if output.exists() and not output.is_dir():
        raise OutputError(f"campaign.output {output} is a file, not a directory")
    marker = output / MARKER
    if output.is_dir():
        if marker.is_file() and not marker.is_symlink():
            owner = _marker_campaign(marker)
            if owner != campaign.name:
                raise OutputError(
                    f"campaign.output {output} belongs to campaign {owner!r}, not {campaign.name!r}: "
                    f"choose another output"
                )
        else:
            entries = list(output.iterdir())
            foreign = sorted(
                p.name for p in entries if p.is_symlink() or (p.name not in ENTRIES and not is_temporary(p))
            )
            legacy = (output / "cases").is_dir() and (output / LEDGER_FILE).is_file()
            if foreign or (entries and not legacy):
                what = f"it holds {foreign[0]!r}" if foreign else f"it has no cases/ and {LEDGER_FILE}"
                raise OutputError(
                    f"campaign.output {output} is not empty and is not a campaign output (no {MARKER}; {what}): "
                    f"choose a new or empty directory"
                )
    try:
        output.mkdir(parents=True, exist_ok=True)
        if not marker.is_file():
            with atomic_output(marker) as tmp:
                tmp.write_text(json.dumps({"campaign": campaign.name, "created": _now(), "host": socket.gethostname()}))
    except OSError as err:
        raise OutputError(f"campaign.output {output}: cannot be created or written ({err})") from None
    return output


def _marker_campaign(marker: Path) -> str:
    try:
        owner = json.loads(marker.read_text()).get("campaign")
    except (OSError, ValueError, AttributeError):
        owner = None
    if not isinstance(owner, str):
        raise OutputError(f"{marker}: not a campaign marker (a JSON object naming the campaign)")
    return owner


@contextlib.contextmanager
def locked(campaign: Campaign, *, wait: bool = False) -> Iterator[Path]:
    """Hold the exclusive lock of the campaign's output for the duration of the block.

    Parameters
    ----------
    campaign : Campaign
        Its output must have been claimed (:func:`claim`).
    wait : bool
        Wait for another run to release the lock instead of refusing.

    Raises
    ------
    OutputError
        Another run holds the lock (and ``wait`` is false), or the lock file is a link.
    """
    path = campaign.output / LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as err:
        raise OutputError(f"{path}: cannot be opened as the campaign's lock file ({err.strerror})") from None
    with os.fdopen(fd, "r+") as handle:
        try:
            fcntl.lockf(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = handle.read().strip() or "another run"
            if not wait:
                raise OutputError(
                    f"campaign.output {campaign.output} is in use by {holder}: wait for it to end, or pass --wait"
                ) from None
            log.info("%s: waiting for %s to release %s", campaign.name, holder, campaign.output)
            fcntl.lockf(handle, fcntl.LOCK_EX)
        handle.seek(0)
        handle.truncate()
        handle.write(f"campaign {campaign.name} (pid {os.getpid()} on {socket.gethostname()}, since {_now()})\n")
        handle.flush()
        try:
            yield campaign.output
        finally:
            handle.seek(0)
            handle.truncate()
            handle.flush()
            fcntl.lockf(handle, fcntl.LOCK_UN)


def remove_stale_temporaries(campaign: Campaign) -> int:
    """Remove the temporary files a killed run of this campaign left; return how many.

    Only files of :func:`coupling.atomic.is_temporary` shape, only in the output
    directory itself and in the folders of this campaign's case directories.
    Called under :func:`locked`, so no writer of this output is active.
    """
    folders = [str(campaign.output)] + [
        os.path.join(campaign.directory(case).path, sub) for case in campaign.cases for sub in CASE_FOLDERS
    ]
    count = 0
    for folder in folders:
        try:
            entries = os.scandir(folder)
        except (FileNotFoundError, NotADirectoryError):
            continue
        with entries:
            stale = [e.path for e in entries if is_temporary(e.name) and e.is_file(follow_symlinks=False)]
        for path in stale:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)
            count += 1
    return count


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
