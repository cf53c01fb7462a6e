"""Readers of LIGGGHTS ``dump custom`` files, text and binary, frame by frame.

Only one frame is held in memory at a time, so a long run of many particles can
be read with bounded memory.

Binary dumps (file name ending in ``.bin``) have no column names: the columns
come from the case's record of its deck (``dump_columns``, see
:func:`columns_from_record`).
Their frame layout (LIGGGHTS 3.8, little-endian) is: int64 step, int64 number
of atoms, int32 triclinic flag, 6 x int32 boundary flags, 6 x float64 box
bounds (+ 3 tilt factors when triclinic), int32 values per atom, int32 number
of chunks, then per chunk an int32 count and that many float64 values.

A last frame cut short (a run killed while writing) is dropped with a
:class:`TruncatedDumpWarning` naming the frame and its byte offset; a frame
that is malformed while more data follows it raises :class:`CorruptDumpError`
naming the file and the byte offset.  Given the steps of the frames that were
written (``steps``: :func:`coupling.dem.deck.dump_frame_steps`), a dump must
hold exactly those frames: fewer (a cut frame included), more, or any other
step (a frame repeated or missing) raise :class:`IncompleteDumpError` naming
the file and the frame counts expected and found.
"""

from __future__ import annotations

import mmap
import struct
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coupling.dem.casedir import CaseDirectory
from coupling.fields._text_loops import MALFORMED, TRUNCATED, parse_rows

_HEAD = struct.Struct("<qqi6i6d")
_TILT = struct.Struct("<3d")
_SIZES = struct.Struct("<ii")
_COUNT = struct.Struct("<i")
#: Largest atom count accepted in a frame header (beyond it the header is taken as corrupt).
MAX_ATOMS = 2**40


class CorruptDumpError(ValueError):
    """A dump frame is malformed; the message names the file and byte offset."""


class IncompleteDumpError(CorruptDumpError):
    """A dump does not hold the frames its case's records say were written; the message names the file and the
    frame counts expected and found.  The command line exits with :attr:`exit_status` (a case's products are not
    whole: its run failed, not the command's input)."""

    exit_status = 1


class TruncatedDumpWarning(UserWarning):
    """The last frame of a dump is incomplete and was dropped."""


class _CutShort(Exception):
    """A frame cut short, in a read that must find every frame (``steps`` given)."""


@dataclass(frozen=True)
class Frame:
    """One dump frame.

    Attributes
    ----------
    step : int
        Time step of the frame.
    box : ndarray
        Box bounds, shape (3, 2): ``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]``, m.
    columns : dict of str to ndarray
        Per-atom values by LIGGGHTS column name (``x``, ``vx``, ``radius``...).
    offset : int
        Byte offset of the frame in its file.
    """

    step: int
    box: np.ndarray
    columns: dict[str, np.ndarray]
    offset: int

    @property
    def count(self) -> int:
        """The number of rows (particles or contacts) of the frame."""
        return len(next(iter(self.columns.values()))) if self.columns else 0


def columns_from_record(case_dir: str | Path) -> list[str]:
    """Dump columns recorded by the deck of a case directory (its deck record)."""
    return list(CaseDirectory(case_dir).record()["dump_columns"])


def iter_frames(
    path: str | Path,
    columns: Sequence[str] | None = None,
    *,
    local: bool = False,
    steps: Sequence[int] | None = None,
) -> Iterator[Frame]:
    """Yield the frames of a dump file one at a time.

    Parameters
    ----------
    path : str or Path
        A ``dump custom`` file; binary when its name ends in ``.bin``.
    columns : sequence of str, optional
        Column names of a binary dump, in order (required for ``.bin``; for
        text dumps they are read from the file and this is ignored).
    local : bool
        A text ``dump local`` file (``ITEM: NUMBER OF ENTRIES``, ``ITEM:
        ENTRIES``): its rows are entries (contacts) rather than atoms.
    steps : sequence of int, optional
        The steps of the frames that were written, in order: the file must
        hold exactly these (checked on each frame's header, as it is read).

    Yields
    ------
    Frame

    Raises
    ------
    CorruptDumpError
        A malformed frame followed by more data.
    IncompleteDumpError
        With ``steps``: a frame of another step, fewer frames (a cut one
        included) or more.
    """
    path = Path(path)
    strict = steps is not None
    if local:
        frames = _text_frames(path, b"ENTRIES", strict)
    elif path.suffix == ".bin":
        if not columns:
            raise ValueError(f"{path}: a binary dump has no column names; pass the columns of its deck record")
        frames = _binary_frames(path, list(columns), strict)
    else:
        frames = _text_frames(path, b"ATOMS", strict)
    yield from frames if steps is None else _whole(path, frames, steps)


def _whole(path: Path, frames: Iterator[Frame], steps: Sequence[int]) -> Iterator[Frame]:
    """The ``frames`` of ``path``, refused unless their steps are exactly ``steps``."""
    expected = len(steps)
    written = f"{expected} expected" + (f" ({_steps_said(steps)})" if expected else "")
    index = 0
    while True:
        try:
            frame = next(frames, None)
        except _CutShort as cut:
            raise IncompleteDumpError(f"{path}: {index} whole frame(s) found, {written}: {cut}") from None
        if frame is None:
            break
        if index >= expected or frame.step != steps[index]:
            more, exact = _count(frames)
            what = "beyond the last" if index >= expected else f"where step {steps[index]} was written"
            raise IncompleteDumpError(
                f"{path}: frame {index} is step {frame.step}, {what} (frames repeated, missing or out of order): "
                f"{'' if exact else 'at least '}{index + 1 + more} frame(s) found, {written}"
            )
        yield frame
        index += 1
    if index < expected:
        raise IncompleteDumpError(
            f"{path}: {index} frame(s) found, {written}: the dump ends before step {steps[index]}"
        )


def _steps_said(steps: Sequence[int]) -> str:
    if len(steps) == 1:
        return f"step {steps[0]}"
    return f"steps {steps[0]} to {steps[-1]} every {steps[1] - steps[0]}"


def _count(frames: Iterator[Frame]) -> tuple[int, bool]:
    """How many more frames ``frames`` holds, and whether that is exact (not when one is cut or damaged)."""
    count = 0
    try:
        for _ in frames:
            count += 1
    except (_CutShort, CorruptDumpError):
        return count, False
    return count, True


def _truncated(path: Path, index: int, offset: int, what: str, strict: bool) -> None:
    if strict:
        raise _CutShort(f"frame {index} at byte {offset} is cut short ({what})")
    warnings.warn(
        f"{path}: frame {index} at byte {offset} is cut short ({what}); it was dropped",
        TruncatedDumpWarning,
        stacklevel=3,
    )


def _binary_frames(path: Path, columns: list[str], strict: bool) -> Iterator[Frame]:
    size = path.stat().st_size
    with open(path, "rb") as f:
        index = 0
        while True:
            offset = f.tell()
            if offset == size:
                return
            head = f.read(_HEAD.size)
            if len(head) < _HEAD.size:
                _truncated(path, index, offset, "incomplete header", strict)
                return
            step, natoms, triclinic, *rest = _HEAD.unpack(head)
            box = np.array(rest[6:12], dtype=float).reshape(3, 2)
            if triclinic not in (0, 1) or not 0 <= natoms <= MAX_ATOMS or step < 0:
                raise CorruptDumpError(
                    f"{path}: frame {index} at byte {offset}: implausible header "
                    f"(step {step}, atoms {natoms}, triclinic {triclinic})"
                )
            if triclinic and len(f.read(_TILT.size)) < _TILT.size:
                _truncated(path, index, offset, "incomplete header", strict)
                return
            sizes = f.read(_SIZES.size)
            if len(sizes) < _SIZES.size:
                _truncated(path, index, offset, "incomplete header", strict)
                return
            per_atom, nchunk = _SIZES.unpack(sizes)
            if per_atom != len(columns) or nchunk < 0 or nchunk > max(natoms, 1) * 4096:
                raise CorruptDumpError(
                    f"{path}: frame {index} at byte {offset}: {per_atom} values per atom and "
                    f"{nchunk} chunks, expected {len(columns)} columns {columns}"
                )
            expected = natoms * per_atom
            values = np.empty(expected, dtype="<f8")  # chunks are read straight into one buffer
            view = values.data.cast("B")
            got = 0
            for _ in range(nchunk):
                raw = f.read(_COUNT.size)
                if len(raw) < _COUNT.size:
                    _truncated(path, index, offset, "incomplete chunk", strict)
                    return
                (n,) = _COUNT.unpack(raw)
                if n < 0 or got + n > expected or n % per_atom:
                    raise CorruptDumpError(
                        f"{path}: frame {index} at byte {offset}: chunk of {n} values does "
                        f"not fit {natoms} atoms x {per_atom} columns"
                    )
                if f.readinto(view[8 * got : 8 * (got + n)]) < 8 * n:
                    _truncated(path, index, offset, "incomplete data", strict)
                    return
                got += n
            if got != expected:
                raise CorruptDumpError(
                    f"{path}: frame {index} at byte {offset}: {got} values for {natoms} atoms x {per_atom} columns"
                )
            table = values.reshape(natoms, per_atom)
            yield Frame(int(step), box, {name: table[:, i].copy() for i, name in enumerate(columns)}, offset)
            index += 1


def _text_frames(path: Path, item: bytes, strict: bool) -> Iterator[Frame]:
    if path.stat().st_size == 0:
        return
    # raised once the map is closed: an exception's traceback would pin the map's buffer
    cut, corrupt, other = None, None, None
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        buf = np.frombuffer(mm, dtype=np.uint8)  # the rows are parsed in place, compiled
        try:
            index = 0
            while True:
                offset = mm.tell()
                first = mm.readline()
                if not first:
                    break
                try:
                    if not first.endswith(b"\n"):
                        raise EOFError("ends inside its first line")
                    frame = _text_frame(mm, buf, first, offset, item)
                except EOFError as err:
                    cut = (index, offset, str(err))
                    break
                except (ValueError, IndexError) as err:
                    corrupt = f"{path}: frame {index} at byte {offset}: {err}"
                    break
                except BaseException as err:
                    other = err.with_traceback(None)
                    break
                yield frame
                index += 1
        finally:
            del buf
    if cut is not None:
        _truncated(path, *cut, strict)
    if corrupt is not None:
        raise CorruptDumpError(corrupt)
    if other is not None:
        raise other


def _expect(f, label: bytes) -> bytes:
    line = f.readline()
    if not line or not line.endswith(b"\n"):
        raise EOFError(f"ends before {label.decode()}")
    if not line.startswith(label):
        raise ValueError(f"expected {label.decode()!r}, found {line[:40]!r}")
    return line


def _value_line(f) -> bytes:
    line = f.readline()
    if not line or not line.endswith(b"\n"):
        raise EOFError("ends inside the header")
    return line


def _text_frame(f, buf: np.ndarray, first: bytes, offset: int, item: bytes) -> Frame:
    if not first.startswith(b"ITEM: TIMESTEP"):
        raise ValueError(f"expected 'ITEM: TIMESTEP', found {first[:40]!r}")
    step = int(_value_line(f))
    _expect(f, b"ITEM: NUMBER OF " + item)
    natoms = int(_value_line(f))
    what = item.decode().lower()
    if not 0 <= natoms <= MAX_ATOMS:
        raise ValueError(f"implausible {what} count {natoms}")
    _expect(f, b"ITEM: BOX BOUNDS")
    box = np.array([[float(v) for v in _value_line(f).split()[:2]] for _ in range(3)])
    names = _expect(f, b"ITEM: " + item).decode().split()[2:]
    start = f.tell()
    if 2 * natoms * len(names) > buf.size - start:  # each value takes at least a digit and a blank
        raise EOFError(f"{natoms} {what} rows announced, the file holds fewer")
    values = np.empty(natoms * len(names))
    status, end, rows, slow = parse_rows(buf, start, natoms, len(names), values)
    if status == TRUNCATED:
        raise EOFError(f"{rows} of {natoms} {what} rows")
    if status == MALFORMED:
        raise ValueError(f"row {rows} of {natoms} {what} rows does not hold {len(names)} values")
    if slow:  # numbers the compiled parse does not convert exactly (17 digits, nan...): float() them
        values = np.array(bytes(buf[start:end]).split(), dtype=float)
    f.seek(end)
    table = values.reshape(natoms, len(names))
    return Frame(step, box, {name: table[:, i].copy() for i, name in enumerate(names)}, offset)
