"""A campaign's output is owned, locked and cleaned of its own leftovers only (no LIGGGHTS, no MPI)."""

import dataclasses
import subprocess
import sys
import textwrap

import pytest

from coupling.atomic import temporary_path
from coupling.campaign.config import load_campaign
from coupling.campaign.ledger import read_ledger
from coupling.campaign.output import LOCK, MARKER, OutputError, claim, locked, remove_stale_temporaries
from coupling.cli import main

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def campaign_at(tmp_path, output="out"):
    path = tmp_path / "c.toml"
    path.write_text(f'[campaign]\nbase_scene = "{TINY}"\noutput = "{output}"\n[sweep]\n"geometry.slope_deg" = [30.0]\n')
    return load_campaign(path)


def test_a_new_output_is_claimed_with_a_marker_and_claimed_again(tmp_path):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    assert (campaign.output / MARKER).is_file()
    (campaign.output / "notes.txt").write_text("mine")  # a claimed output may hold anything
    claim(campaign)


def test_a_file_or_a_foreign_folder_is_refused_and_left_alone(tmp_path):
    (tmp_path / "afile").write_text("data")
    with pytest.raises(OutputError, match="is a file, not a directory"):
        claim(campaign_at(tmp_path, "afile"))
    assert (tmp_path / "afile").read_text() == "data"
    user = tmp_path / "user"
    (user / "sub").mkdir(parents=True)
    for name in (".draft.tmp", "sub/.env.tmpl", "thesis.tex"):
        (user / name).write_text("keep")
    with pytest.raises(OutputError, match="is not empty and is not a campaign output"):
        claim(campaign_at(tmp_path, "user"))
    assert sorted(p.name for p in user.rglob("*")) == [".draft.tmp", ".env.tmpl", "sub", "thesis.tex"]
    assert not (user / MARKER).exists()


def test_the_root_folder_is_refused(tmp_path):
    with pytest.raises(OutputError, match=r"campaign\.output / is not empty and is not a campaign output"):
        claim(campaign_at(tmp_path, "/"))


def test_an_output_made_before_the_marker_is_adopted(tmp_path):
    campaign = campaign_at(tmp_path)
    (campaign.output / "cases").mkdir(parents=True)
    (campaign.output / "ledger.jsonl").write_text("")
    claim(campaign)
    assert (campaign.output / MARKER).is_file()


def test_only_temporaries_of_the_projects_shape_in_the_campaigns_folders_are_removed(tmp_path):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    (case,) = campaign.cases
    folder = campaign.directory(case).path
    (folder / "meshes").mkdir(parents=True)
    ours = [
        temporary_path(campaign.output / "campaign.nc"),
        temporary_path(folder / "fields.nc"),
        temporary_path(folder / "meshes" / "wall.stl"),
    ]
    theirs = [folder / ".draft.tmp", folder / ".env.tmpl", campaign.output / "elsewhere" / temporary_path("x.nc").name]
    for path in ours + theirs:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x")
    assert remove_stale_temporaries(campaign) == len(ours)
    assert not any(p.exists() for p in ours) and all(p.exists() for p in theirs)


HOLDER = textwrap.dedent(
    """
    import sys
    from coupling.campaign.config import load_campaign
    from coupling.campaign.output import locked
    with locked(load_campaign(sys.argv[1])):
        print("held", flush=True)
        sys.stdin.readline()
    """
)


def test_a_second_run_on_a_locked_output_refuses_and_says_who_holds_it(tmp_path, capsys):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(campaign.path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputError, match=rf"is in use by campaign c \(pid {holder.pid} on "):
            with locked(campaign):
                pass
        assert main(["-q", "run", str(campaign.path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "in use by campaign c" in err[0] and "--wait" in err[0]
        assert not (campaign.output / "cases").exists()  # nothing ran
    finally:
        holder.communicate("\n", timeout=30)
    with locked(campaign):  # released: free again
        assert "campaign c" in (campaign.output / LOCK).read_text()


def test_a_damaged_ledger_is_reported_with_its_line_and_kept(tmp_path, capsys):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    ledger = campaign.output / "ledger.jsonl"
    ledger.write_text('{"token": "a"}\nnot json\n')
    with pytest.raises(ValueError, match="line 2 is not a ledger entry"):
        read_ledger(ledger)
    assert main(["-q", "run", str(campaign.path)]) == 2
    assert "ledger.jsonl: line 2" in capsys.readouterr().err
    assert ledger.read_text() == '{"token": "a"}\nnot json\n'


def test_a_folder_with_only_campaign_looking_files_or_another_campaigns_marker_is_refused(tmp_path):
    campaign = campaign_at(tmp_path)
    campaign.output.mkdir()
    (campaign.output / "campaign.nc").write_text("the user's own file")
    with pytest.raises(OutputError, match=r"it has no cases/ and ledger\.jsonl"):
        claim(campaign)
    assert (campaign.output / "campaign.nc").read_text() == "the user's own file"
    other = tmp_path / "other"
    other.mkdir()
    (other / MARKER).write_text('{"campaign": "slopes"}')
    with pytest.raises(OutputError, match="belongs to campaign 'slopes', not 'c'"):
        claim(campaign_at(tmp_path, "other"))


def test_a_user_file_shaped_like_an_old_temporary_is_kept(tmp_path):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    keep = campaign.output / ".thesis.v2.2024.tmp"
    keep.write_text("keep")
    assert remove_stale_temporaries(campaign) == 0 and keep.read_text() == "keep"


def test_a_lock_file_that_is_a_link_is_refused_and_its_target_untouched(tmp_path):
    campaign = campaign_at(tmp_path)
    claim(campaign)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (campaign.output / LOCK).symlink_to(victim)
    with pytest.raises(OutputError, match="cannot be opened as the campaign's lock file"):
        with locked(campaign):
            pass
    assert victim.read_text() == "precious"
    link_only = tmp_path / "links"
    link_only.mkdir()
    (link_only / LOCK).symlink_to(victim)
    with pytest.raises(OutputError, match="is not empty and is not a campaign output"):
        claim(campaign_at(tmp_path, "links"))


ASSEMBLY_PROBE = textwrap.dedent(
    """
    import sys
    from coupling.campaign.config import load_campaign
    from coupling.campaign.output import OutputError, locked
    try:
        with locked(load_campaign(sys.argv[1])):
            print("free")
    except OutputError:
        print("held")
    """
)


def test_the_campaign_file_is_written_while_the_output_is_still_locked(tmp_path):
    from coupling.campaign.scheduler import run_campaign

    campaign = campaign_at(tmp_path)
    seen = []

    def probe(outcomes):
        done = subprocess.run(
            [sys.executable, "-c", ASSEMBLY_PROBE, str(campaign.path)], capture_output=True, text=True, timeout=60
        )
        seen.append(done.stdout.strip())

    run_campaign(dataclasses.replace(campaign, cases=()), after=probe)  # no case to run: straight to the end
    assert seen == ["held"]
