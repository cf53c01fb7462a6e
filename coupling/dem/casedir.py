"""The case directory: one handle that owns a case's folder, names its files and checks itself.

Modelled on signac's ``Job``.  Every per-case file name is defined here and
nowhere else; the deck writer, the LIGGGHTS runner, the conversion, the
campaign and the study all reach a case's files through a
:class:`CaseDirectory`.

A case directory holds, in the order they are made:

=========================  ==========================================================
``scene.json``             the resolved scene (every default filled in)
``deck.json``              what readers need to know about the deck (steps, columns)
``in.liggghts``            the deck, runnable with plain ``liggghts -in in.liggghts``
``meshes/*.stl``           the chute's meshes
``wall_force.txt``         the wall force logged by LIGGGHTS
``post/particles.bin``     the particle dump
``post/contacts_*.txt``    the contact dumps (particle pairs, particle-mesh), with ``outputs.stress``
``log.liggghts``           LIGGGHTS' log; ``screen.txt`` its screen output
``restart_forced_*.data``  a restart LIGGGHTS writes when told to stop (SIGTERM): removed when the run ends
``run.json``               the run's outcome (:class:`coupling.dem.runner.RunResult`)
``fields.nc``              the depth-averaged fields (:mod:`coupling.fields`)
``model.nc``               the shock model fed with them (:mod:`coupling.analysis`)
``status.json``            a campaign's record that the case is finished
=========================  ==========================================================

**Identity.**  A case is identified by :func:`coupling.records.canonical_hash`
of its resolved scene (:meth:`coupling.dem.scene.Scene.case_id`): what its
LIGGGHTS run depends on, and only that (the conversion's and the model's
settings identify ``fields.nc`` and ``model.nc`` in a campaign's
``status.json``, :mod:`coupling.campaign.process`); ``deck.json``
records it when the deck is written.  :meth:`CaseDirectory.problem` says
whether ``scene.json`` still hashes to that identity (and to the directory's
name, for a campaign's case), so a hand-edited scene is reported and never
trusted; :func:`coupling.dem.deck.case_problem` adds that the deck, its record
and its meshes are what that scene renders.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
import time
from pathlib import Path
from typing import Any

from coupling.atomic import atomic_output
from coupling.dem.scene import Scene, scene_from_dict
from coupling.records import ConfigError

#: The keys of a file's fingerprint (:meth:`CaseDirectory.fingerprint`; ``mtime_ns`` may be absent in older ones).
FINGERPRINT_KEYS = frozenset({"bytes", "sha256", "mtime_ns"})


class CaseDirectory:
    """A handle on one case's folder.

    Parameters
    ----------
    path : str or Path
        The folder (it need not exist yet).
    """

    SCENE = "scene.json"
    RECORD = "deck.json"
    DECK = "in.liggghts"
    MESHES = "meshes"
    FORCE = "wall_force.txt"
    DUMP = "post/particles.bin"
    #: Contact dumps (text: LIGGGHTS 3.8 writes ``dump local`` into a ``.bin`` file as text headers with cut data).
    PAIR_CONTACTS = "post/contacts_pair.txt"
    WALL_CONTACTS = "post/contacts_wall.txt"
    LOG = "log.liggghts"
    SCREEN = "screen.txt"
    RUN = "run.json"
    FIELDS = "fields.nc"
    MODEL = "model.nc"
    STATUS = "status.json"
    #: The files a LIGGGHTS run and what follows it produce (removed before a new run, and only these).
    PRODUCTS = (FORCE, DUMP, PAIR_CONTACTS, WALL_CONTACTS, LOG, SCREEN, RUN, FIELDS, MODEL, STATUS)
    #: The restart LIGGGHTS writes of its own accord when told to stop (SIGTERM, SIGINT), named by its step
    #: (``restart_forced_liggghts_%ld.data`` in LIGGGHTS 3.8): a product too, never resumed from.
    FORCED_RESTARTS = "restart_forced_liggghts_*.data"
    #: Seconds a fingerprint waits after its file was last written, so that any later write changes the file's
    #: modification time (the kernel stamps it with a clock that advances in ticks of at most 10 ms).
    SETTLE = 0.05

    def __init__(self, path: str | Path) -> None:
        self._folder = str(path)

    @functools.cached_property
    def path(self) -> Path:
        """The folder (made a :class:`~pathlib.Path` on first use: a resume makes one handle per case and file)."""
        return Path(self._folder)

    def __repr__(self) -> str:
        return f"CaseDirectory({str(self.path)!r})"

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    @property
    def name(self) -> str:
        """The folder's name (a campaign names it by the case id)."""
        return self.path.name

    @classmethod
    def mesh(cls, name: str) -> str:
        """Relative path of the STL file of mesh ``name``, as the deck names it."""
        return f"{cls.MESHES}/{name}.stl"

    def exists(self, name: str) -> bool:
        """Whether the case's file ``name`` (one of the class's file names) exists."""
        return (self.path / name).exists()

    def is_case(self) -> bool:
        """Whether the folder holds a deck record written by :func:`coupling.dem.deck.write_case`."""
        record = self.read_json(self.RECORD, missing_ok=True)
        return isinstance(record, dict) and "case_id" in record

    def read_json(self, name: str, *, missing_ok: bool = False) -> Any:
        """The parsed JSON file ``name`` of the case.

        Parameters
        ----------
        name : str
            The file's name in the case directory (one of the class's file names).
        missing_ok : bool, optional
            Return None for a missing file instead of raising.

        Returns
        -------
        Any
            The parsed content, or None when the file is missing and ``missing_ok``.

        Raises
        ------
        FileNotFoundError
            The file is missing (unless ``missing_ok``: then None).
        ValueError
            The file is not valid JSON; the message names it.
        """
        path = os.path.join(self._folder, name)
        try:
            with open(path, encoding="utf-8") as handle:
                text = handle.read()
        except UnicodeDecodeError:
            raise ValueError(f"{path}: not a UTF-8 text file") from None
        except FileNotFoundError:
            if missing_ok:
                return None
            raise FileNotFoundError(f"{path}: missing (is {self.path} a case directory?)") from None
        try:
            return json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: not valid JSON ({err})") from None

    def inside(self, name: str) -> Path:
        """The path of the case's file ``name``, refusing one that a link leads out of the case directory.

        Raises
        ------
        ValueError
            The file, or a folder on the way to it, is a link.
        """
        path = self.path / name
        step = path
        while step != self.path and self.path in step.parents:
            if step.is_symlink():
                raise ValueError(f"{step}: a link inside the case directory {self.path}: refusing to follow it")
            step = step.parent
        return path

    def write_json(self, name: str, data: Any) -> Path:
        """Write ``data`` as the JSON file ``name``, atomically (temporary name, then rename).

        Parameters
        ----------
        name : str
            The file's name in the case directory.
        data : Any
            The content (keys sorted, indented; values JSON cannot encode are written as their ``str``).

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        ValueError
            The file, or a folder on the way to it, is a link (:meth:`inside`).
        """
        path = self.inside(name)
        with atomic_output(path) as tmp:
            tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")
        return path

    def write_text(self, name: str, text: str) -> Path:
        """Write the text file ``name``, atomically.

        Parameters
        ----------
        name : str
            The file's name in the case directory (its parent folders are created).
        text : str
            The file's content.

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        ValueError
            The file, or a folder on the way to it, is a link (:meth:`inside`).
        """
        path = self.inside(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_output(path) as tmp:
            tmp.write_text(text)
        return path

    def record(self) -> dict:
        """The deck record (``deck.json``).

        Raises
        ------
        ValueError
            It is not a JSON object with a case id.
        """
        record = self.read_json(self.RECORD)
        if not isinstance(record, dict) or "case_id" not in record:
            raise ValueError(f"{self.path / self.RECORD}: not a deck record (a JSON object with a case_id)")
        return record

    def run_record(self) -> dict | None:
        """The outcome of the last LIGGGHTS run (``run.json``), or None if the case has not been run.

        Raises
        ------
        ValueError
            It is not a run record (a JSON object with ``status``, ``wall_time``,
            ``cpu_time`` and ``liggghts_version``).
        """
        run = self.read_json(self.RUN, missing_ok=True)
        if run is None:
            return None
        missing = [
            k
            for k in ("status", "wall_time", "cpu_time", "liggghts_version")
            if not isinstance(run, dict) or k not in run
        ]
        if missing:
            raise ValueError(f"{self.path / self.RUN}: not a run record (no {missing[0]})")
        return run

    def inputs(self) -> tuple[str, ...]:
        """The files the deck writer made: the scene, the deck record, the deck and the meshes it names."""
        return (self.SCENE, self.RECORD, self.DECK, *self.record()["meshes"])

    def dem_files(self) -> tuple[str, ...]:
        """The files of a successful LIGGGHTS run that the conversion reads (the kept dumps among them).

        The wall force, the log and the run record always; the particle dump
        and the contact dumps when the deck record says the deck writes them.
        """
        record = self.record()
        dumps = (self.DUMP,) if record.get("dump_steps") else ()
        contacts = (self.PAIR_CONTACTS, self.WALL_CONTACTS) if "contact_columns" in record else ()
        return (self.FORCE, *dumps, *contacts, self.LOG, self.RUN)

    def fingerprint(self, name: str) -> dict[str, Any]:
        """Size, SHA-256 and modification time of the case's file ``name``, to tell later whether it changed.

        Returns only once the file's modification time is :data:`SETTLE` in
        the past, so that a later write, even of the same size, stamps it
        with another time (:meth:`changed` trusts an unchanged size and time).
        """
        info = (self.path / name).stat()
        digest = self._sha256(name)
        time.sleep(max(0.0, info.st_mtime_ns / 1e9 + self.SETTLE - time.time()))
        return {"bytes": info.st_size, "sha256": digest, "mtime_ns": info.st_mtime_ns}

    def changed(self, fingerprints: dict[str, dict[str, Any]]) -> str | None:
        """The first of the fingerprinted files that is missing or differs, said in words; None if all match.

        A file whose size and modification time are those recorded is not read
        again (a campaign of 10 000 cases resumes in seconds); any other is
        compared by size and SHA-256.  A fingerprint without a time (recorded
        by an earlier version) is always compared by checksum.
        """
        for name, expected in fingerprints.items():
            path = os.path.join(self._folder, name)  # not pathlib: this runs for every file of every case on a resume
            if not isinstance(expected, dict) or not {"bytes", "sha256"} <= set(expected) <= FINGERPRINT_KEYS:
                return f"the fingerprint recorded for {name} is damaged"
            try:
                info = os.stat(path)
            except OSError:
                info = None
            if info is None or not stat.S_ISREG(info.st_mode):
                return f"{name} is missing"
            if info.st_size == expected["bytes"] and info.st_mtime_ns == expected.get("mtime_ns"):
                continue
            if info.st_size != expected["bytes"] or self._sha256(name) != expected["sha256"]:
                return f"{name} is not the file that was written (size or checksum differ)"
        return None

    def _sha256(self, name: str) -> str:
        digest = hashlib.sha256()
        with open(self.path / name, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()

    def scene(self, expected_id: str | None = None) -> Scene:
        """The case's scene, once its identity is checked.

        ``scene.json`` must be a valid scene that hashes to the case id in
        ``deck.json`` and, when given, to ``expected_id`` (a campaign's case
        directory is named by it).

        Raises
        ------
        ValueError
            What is wrong, in one line (``scene.json`` invalid, missing, or
            changed after the deck was written).
        """
        try:
            data = self.read_json(self.SCENE)
            record = self.record()
            scene = scene_from_dict(data)
        except ConfigError as err:
            raise ValueError(f"{self.SCENE} is not a valid scene: {err}") from None
        except OSError as err:
            raise ValueError(str(err)) from None
        actual = scene.case_id()
        if record.get("case_id") != actual:
            raise ValueError(f"{self.SCENE} hashes to {actual}, not to the case id {record.get('case_id')} of its deck")
        if expected_id is not None and actual != expected_id:
            raise ValueError(f"{self.SCENE} hashes to {actual}, not to its directory's case id {expected_id}")
        return scene

    def problem(self, expected_id: str | None = None) -> str | None:
        """What is wrong with the case's identity (see :meth:`scene`), or None."""
        try:
            self.scene(expected_id)
        except ValueError as err:
            return str(err)
        return None

    def forced_restarts(self) -> list[str]:
        """The names of the restarts LIGGGHTS left in the case when it was told to stop (:data:`FORCED_RESTARTS`)."""
        return sorted(p.name for p in self.path.glob(self.FORCED_RESTARTS)) if self.path.is_dir() else []

    def clear_products(self, names: tuple[str, ...] | None = None) -> list[str]:
        """Remove the case's products, the files of :data:`PRODUCTS` and its forced restarts (or only ``names``
        of them), and nothing else; return the names removed."""
        names = (*self.PRODUCTS, *self.forced_restarts()) if names is None else names
        paths = [self.inside(name) for name in names]  # refused whole, before anything is removed
        removed = []
        for name, path in zip(names, paths):
            if path.is_file():
                path.unlink()
                removed.append(name)
        return removed
