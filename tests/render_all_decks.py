"""Render the case folder of every case of every campaign, and of every scene file, into one directory.

A check of refactors that must keep decks byte-identical: render with the starting commit and with the new one, then
compare the two trees::

    PYTHONPATH=/tmp/base python tests/render_all_decks.py /tmp/decks_before   # the starting commit's package
    python tests/render_all_decks.py /tmp/decks_after
    diff -r /tmp/decks_before /tmp/decks_after && echo identical

Each case is written by :func:`coupling.dem.deck.write_case` (deck, meshes, ``deck.json``, ``scene.json``) into
``<output>/<campaign or scene>/<case id>/``; a case the writer refuses (a depth-averaged case has no deck) leaves its
one-line reason in ``refused.txt`` instead, so a change in what is refused shows in the diff too.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coupling.campaign.config import load_campaign
from coupling.dem.deck import write_case
from coupling.dem.scene import load_scene
from coupling.records import ConfigError

ROOT = Path(__file__).resolve().parents[1]
#: Fragment families no campaign uses, on the small impact scene: a rough bed, cohesion and rolling friction, a
#: release with a velocity and no settling, a run until arrest, clumps on a rough bed, the contact dumps.
VARIANTS = {
    "rough_bed": {"bed": {"kind": "rough"}},
    "cohesion": {"contacts": {"particle_wall": {"cohesion": 50.0}}},
    "thrown": {"release": {"mass": 5.0, "settle_time": 0.0, "velocity": 2.0}},
    "arrest": {"numerics": {"end": "arrest"}},
    "clumps_rough": {"particles": {"shape": "dimer"}, "bed": {"kind": "rough"}},
    "stress": {"outputs": {"stress": True, "dump_interval": 0.01}},
}


def _write(scene, folder: Path) -> None:
    """One case folder, or its refusal."""
    try:
        write_case(scene, folder / scene.case_id())
    except Exception as err:  # the refusal itself is what is compared
        (folder / scene.case_id()).mkdir(parents=True, exist_ok=True)
        (folder / scene.case_id() / "refused.txt").write_text(f"{type(err).__name__}: {err}\n")


def render_all(output: Path) -> int:
    """Write every campaign's and every scene file's cases under ``output``; return the number of cases."""
    count = 0
    for path in sorted((ROOT / "campaigns").glob("*.toml")):
        try:
            cases = load_campaign(path, output=output / "unused").cases
        except ConfigError as err:  # not a DEM campaign (model_slopes.toml is read by 'wallimpact model')
            (output / path.stem).mkdir(parents=True)
            (output / path.stem / "refused.txt").write_text(f"{err}\n")
            continue
        for case in cases:
            _write(case.scene, output / path.stem)
            count += 1
    for path in sorted((ROOT / "campaigns" / "scenes").glob("*.toml")) + sorted((ROOT / "tests/scenes").glob("*.toml")):
        _write(load_scene(path), output / f"scene_{path.stem}")
        count += 1
    small = load_scene(ROOT / "campaigns" / "scenes" / "impact_small.toml")
    for name, changes in VARIANTS.items():
        _write(small.replace(**changes), output / f"variant_{name}")
        count += 1
    return count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, help="a new directory")
    args = parser.parse_args(argv)
    if args.output.exists():
        parser.error(f"{args.output} exists: give a new directory")
    print(f"{render_all(args.output)} cases rendered into {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
