"""docs/study/scripts/regenerate.sh: it names only campaigns that exist and refuses an unknown part."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "docs" / "study" / "scripts" / "regenerate.sh"


def test_every_campaign_the_script_reads_is_shipped():
    names = set(re.findall(r"\$C/(\w+)\.toml", SCRIPT.read_text()))
    assert {"slopes", "ladder", "ladder_check", "shape_ladder", "runout", "seed_fidelity"} <= names
    assert [name for name in sorted(names) if not (ROOT / "campaigns" / f"{name}.toml").is_file()] == []


def test_every_generated_file_it_moves_is_a_file_the_docs_hold():
    moved = re.findall(r'mv "\$tmp/\w+\.md" "\$OUT/(\w+\.md)"', SCRIPT.read_text())
    assert moved == ["clump_damping.md", "gate_reset_seed_fidelity.md"]
    assert all((ROOT / "docs" / "study" / name).is_file() for name in moved)


def test_an_unknown_part_is_refused_in_one_line_with_exit_2(tmp_path):
    done = subprocess.run(
        ["bash", str(SCRIPT), "nonsense"],
        capture_output=True,
        text=True,
        env={"OUT": str(tmp_path), "PATH": "/usr/bin:/bin"},
    )
    assert done.returncode == 2
    allowed = "study assumptions feeding fidelity design reports variants band"
    assert done.stderr.strip().splitlines() == [f"regenerate.sh: unknown part 'nonsense' (allowed: {allowed})"]
    assert list(tmp_path.iterdir()) == []
