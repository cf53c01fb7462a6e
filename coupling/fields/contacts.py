"""The one reader of a case's contact dumps (``outputs.stress``), frame by frame beside the particle dump.

A case with ``outputs.stress`` holds two text ``dump local`` files written on
the particle dump's frames (:data:`coupling.dem.deck.CONTACT_DUMPS`): the
particle pairs in contact and the particle-mesh contacts.  Their columns are
named ``c_contacts_pair[1]``... in the files; the case's deck record
(``contact_columns``) gives what each one is.  Corrupt or cut input is refused
as by :mod:`coupling.fields.dump`, naming the file.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import CONTACT_DUMPS, ContactDump
from coupling.fields.coarse import first_refused
from coupling.fields.dump import CorruptDumpError, iter_frames


@dataclass(frozen=True)
class ContactFrame:
    """The contacts of one frame.

    Attributes
    ----------
    step : int
        Time step of the frame.
    pair, wall : dict of str to ndarray
        Per-contact values by the deck record's column names (``x1``... ``fz``
        for pairs; ``xc``... ``fz`` for particle-mesh contacts).
    meshes : list of str
        The mesh of each ``wall["mesh"]`` index.
    """

    step: int
    pair: dict[str, np.ndarray]
    wall: dict[str, np.ndarray]
    meshes: list[str]


def _named(path: Path, frame, dump: ContactDump, columns: list[str], index: int) -> dict[str, np.ndarray]:
    expected = dump.labels()
    if len(columns) != len(expected):
        raise ValueError(f"{path}: the deck record names {len(columns)} columns, the deck writes {len(expected)}")
    if list(frame.columns) != expected:
        raise CorruptDumpError(
            f"{path}: frame {index} at byte {frame.offset}: columns {list(frame.columns)}, expected {expected}"
        )
    named = {name: frame.columns[label] for name, label in zip(columns, expected)}
    problem = first_refused(named)
    if problem is not None:
        raise ValueError(f"{path}: frame {index} (step {frame.step}): column {problem}")
    return named


def iter_contact_frames(case_dir: str | Path, steps: Sequence[int] | None = None) -> Iterator[ContactFrame]:
    """Yield each frame's contacts of a case with ``outputs.stress``, the two dumps read in step.

    Parameters
    ----------
    case_dir : str or Path
        The case directory.
    steps : sequence of int, optional
        The steps of the frames that were written: each dump must hold exactly
        these (:func:`coupling.fields.dump.iter_frames`).

    Yields
    ------
    ContactFrame

    Raises
    ------
    ValueError
        The scene dumps no contacts, the two dumps hold different frames, or a
        value is not finite or beyond 1e300 in magnitude (one line naming the
        file, the frame and its step, and the column).
    CorruptDumpError
        A malformed frame, or one whose columns are not those of the record
        (:class:`~coupling.fields.dump.IncompleteDumpError`: not the frames of
        ``steps``).
    """
    case = CaseDirectory(case_dir)
    record = case.record()
    columns = record.get("contact_columns") or {}
    if not columns:
        raise ValueError(f"{case / case.RECORD}: the scene dumps no contacts (outputs.stress = false)")
    pair_dump, wall_dump = (next(c for c in CONTACT_DUMPS if c.name == name) for name in ("pair", "wall"))
    pair_path, wall_path = case / pair_dump.file, case / wall_dump.file
    walls = iter_frames(wall_path, local=True, steps=steps)
    for index, pair in enumerate(iter_frames(pair_path, local=True, steps=steps)):
        wall = next(walls, None)
        if wall is None:
            raise ValueError(f"{wall_path}: ends at frame {index}, before {pair_path} (step {pair.step})")
        if wall.step != pair.step:
            raise ValueError(f"{wall_path}: frame {index} is step {wall.step}, {pair_path} step {pair.step}")
        yield ContactFrame(
            pair.step,
            _named(pair_path, pair, pair_dump, columns["pair"], index),
            _named(wall_path, wall, wall_dump, columns["wall"], index),
            list(record["contact_meshes"]),
        )
    if next(walls, None) is not None:
        raise ValueError(f"{wall_path}: holds more frames than {pair_path}")


def contact_segments(frame: ContactFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every contact of a frame as a branch start along x, a branch ``(bx, bz)`` and a force ``(fx, fz)``.

    A pair's branch runs from the second particle's centre to the first's, on
    which the force acts; a mesh contact's from the contact point to the
    particle's centre.  The order: the pairs, then the mesh contacts.

    Parameters
    ----------
    frame : ContactFrame
        One frame of :func:`iter_contact_frames`.

    Returns
    -------
    x0 : ndarray
        Start of each branch along the chute, m.
    branch, force : ndarray
        Shape (contacts, 2): x and z components, m and N.
    """
    p, w = frame.pair, frame.wall
    x0 = np.concatenate([p["x2"], w["xc"]])
    bx = np.concatenate([p["x1"] - p["x2"], w["x"] - w["xc"]])
    bz = np.concatenate([p["z1"] - p["z2"], w["z"] - w["zc"]])
    branch = np.column_stack([bx, bz])
    force = np.column_stack([np.concatenate([p["fx"], w["fx"]]), np.concatenate([p["fz"], w["fz"]])])
    return x0, branch, force
