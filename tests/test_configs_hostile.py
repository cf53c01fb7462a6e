"""Hostile and careless configs: one line naming the file or field and the allowed range, before anything runs."""

import re

import pytest

from coupling.cli import main

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"
MODEL = ROOT / "campaigns" / "model_slopes.toml"


def one_line_error(capsys, argv) -> str:
    assert main(["-q", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def scene_file(tmp_path, extra: str) -> str:
    path = tmp_path / "scene.toml"
    path.write_text(TINY.read_text() + "\n" + extra)
    return str(path)


def campaign_file(tmp_path, sweep: str, campaign: str = "", extra: str = "", base=TINY) -> str:
    path = tmp_path / "c.toml"
    path.write_text(f'[campaign]\nbase_scene = "{base}"\noutput = "out"\n{campaign}\n[sweep]\n{sweep}\n{extra}')
    return str(path)


def test_a_scene_path_that_is_a_folder_or_not_text(tmp_path, capsys):
    assert "cannot read the scene file" in one_line_error(capsys, ["deck", str(tmp_path), "-o", str(tmp_path / "c")])
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00[geometry]")
    line = one_line_error(capsys, ["deck", str(binary), "-o", str(tmp_path / "c")])
    assert "binary.toml" in line
    assert not (tmp_path / "c").exists()


BIG = """
[geometry]
chute_length = 1000.0
width = 100.0
wall_height = 10.0
[release]
mass = 1e7
length = 900.0
height = 5.0
"""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (BIG, r"release: 1\.\d+e\+09 particles are asked for; at most 1e\+07 are allowed"),
        (
            TINY.read_text() + '[bed]\nkind = "rough"\ngrain_diameter = 1e-6\n',
            r"rough bed of 8e\+10 grains; at most 1e\+07",
        ),
    ],
    ids=["too many particles", "too many bed grains"],
)
def test_scenes_beyond_the_machine_are_refused_with_the_number(tmp_path, capsys, text, message):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    assert re.search(message, one_line_error(capsys, ["deck", str(path), "-o", str(tmp_path / "c")]))
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    ("sweep", "campaign", "extra", "processors", "message"),
    [
        (
            '"geometry.slope_deg" = [30.0]',
            "",
            "[conversion]\nwidth = 60.0\n",
            "[1, 0, 1]",
            r"conversion.width = 60 d50 .* at most",
        ),
        ('"geometry.slope_deg" = [30.0]', "", "", "[1, 2, 1]", r"numerics.processors = \[1, 2, 1\] needs 2 rank"),
        (
            '"particles.shape" = ["sphere", "dimer"]',
            "ranks_per_case = 2",
            "",
            "[0, 1, 1]",
            r"case particles.shape = 'dimer': numerics.processors must be \[1, N, 1\] for clumps",
        ),
    ],
    ids=["kernel wider than the chute", "processors against ranks", "clumps on the second case"],
)
def test_campaign_rules_are_checked_for_every_case_at_load(
    tmp_path, capsys, sweep, campaign, extra, processors, message
):
    base = tmp_path / "base.toml"
    base.write_text(TINY.read_text().replace("[numerics]\n", f"[numerics]\nprocessors = {processors}\n"))
    path = campaign_file(tmp_path, sweep, campaign, extra, base=base)
    assert re.search(message, one_line_error(capsys, ["run", path]))
    assert not (tmp_path / "out").exists()


def test_a_huge_sweep_is_refused_before_it_is_expanded(tmp_path, capsys, monkeypatch):
    import coupling.campaign.config as config

    built = []
    monkeypatch.setattr(config, "scene_with", lambda *args: built.append(args))
    values = ", ".join(f"{30 + i * 0.01:.2f}" for i in range(1000))
    masses = ", ".join(f"{1 + i * 0.001:.3f}" for i in range(1000))
    path = campaign_file(tmp_path, f'"geometry.slope_deg" = [{values}]\n"release.mass" = [{masses}]')
    assert "the sweep makes 1,000,000 cases; at most 10,000" in one_line_error(capsys, ["run", path])
    assert built == []  # not one case was built


def test_campaign_and_base_scene_paths_that_are_folders(tmp_path, capsys):
    assert "cannot read the campaign file" in one_line_error(capsys, ["run", str(tmp_path)])
    path = campaign_file(tmp_path, '"geometry.slope_deg" = [30.0]', base=tmp_path)
    assert "cannot read the scene file" in one_line_error(capsys, ["run", path])


def test_a_model_config_asking_for_1e11_samples(tmp_path, capsys):
    path = tmp_path / "model.toml"
    path.write_text(re.sub(r"samples = \d+", "samples = 100000000000", MODEL.read_text()))
    line = one_line_error(capsys, ["model", str(path), "-o", str(tmp_path / "out")])
    assert "surge.samples must lie in [2, 1e+06]" in line
    assert not (tmp_path / "out").exists()


def test_a_study_of_nothing_is_an_error(tmp_path, capsys):
    assert "give at least one finished campaign" in one_line_error(capsys, ["study", "-o", str(tmp_path / "s")])
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--shapes", "campaigns/shape_ladder.toml"], "--shapes belong to --fidelity: add it"),
        (["--reference", "x.toml", "--slopes", "y.toml"], "--reference belong to --fidelity"),
        (["--fidelity", "--ladder", "campaigns/ladder.toml"], "--fidelity analyses the shape ladder: give --shapes"),
    ],
)
def test_fidelity_options_without_their_mode_are_refused_before_anything_is_read(tmp_path, capsys, args, message):
    assert message in one_line_error(capsys, ["study", *args, "-o", str(tmp_path / "s")])
    assert not (tmp_path / "s").exists()  # nothing written, not even the report's directory


def test_a_study_of_a_campaign_that_never_ran_is_an_error(tmp_path, capsys):
    path = campaign_file(tmp_path, '"geometry.slope_deg" = [30.0]')
    line = one_line_error(capsys, ["study", "--slopes", path, "-o", str(tmp_path / "s")])
    assert "campaign c: no finished case to analyse" in line
    assert not (tmp_path / "s").exists()


IMPACT = ROOT / "campaigns" / "scenes" / "impact_small.toml"


def impact_with(tmp_path, dump_interval: str) -> str:
    """The small impact (2 878 particles, 2 s, a time step of 9.13e-5 s) with another dump interval."""
    path = tmp_path / f"scene_{dump_interval}.toml"
    text = IMPACT.read_text()
    assert "dump_interval = 0.02" in text
    path.write_text(text.replace("dump_interval = 0.02", f"dump_interval = {dump_interval}"))
    return str(path)


def test_a_dump_more_often_than_every_step_is_refused(tmp_path, capsys):
    line = one_line_error(capsys, ["deck", impact_with(tmp_path, "1e-300"), "-o", str(tmp_path / "c")])
    assert "outputs.dump_interval must be 0 (no dump) or at least one time step (9.13e-05 s); got 1e-300" in line
    assert not (tmp_path / "c").exists()


def test_dumps_too_large_for_the_disk_are_refused_unless_allowed(tmp_path, capsys):
    scene = impact_with(tmp_path, "1e-4")  # a frame every step: 21 913 frames, 4 GB
    line = one_line_error(capsys, ["deck", scene, "-o", str(tmp_path / "c")])
    assert (
        "scene_1e-4.toml: outputs.dump_interval = 0.0001 s makes dumps of about 4.04 GB (21913 frames of 2878" in line
    )
    assert "at most 2 GB a case are allowed" in line and "release.mass" in line and "--allow-large-dumps" in line
    assert not (tmp_path / "c").exists()
    shortest = re.search(r"raise outputs.dump_interval \(at least ([0-9.e+-]+) s\)", line).group(1)
    assert main(["-q", "deck", impact_with(tmp_path, shortest), "-o", str(tmp_path / "fits")]) == 0
    assert main(["-q", "deck", scene, "-o", str(tmp_path / "c"), "--allow-large-dumps"]) == 0
    case = tmp_path / "c"
    (case / "run.json").write_text('{"status": "success"}')
    line = one_line_error(capsys, ["simulate", str(case)])
    assert "c/scene.json: outputs.dump_interval = 0.0001 s makes dumps of about 4.04 GB" in line
    assert (case / "run.json").read_text() == '{"status": "success"}'  # refused before anything is removed
    # allowed, the run goes on to its next check (here: a timeout that is refused, so that no LIGGGHTS starts)
    line = one_line_error(capsys, ["simulate", str(case), "--allow-large-dumps", "--timeout", "0"])
    assert "timeout must be a positive number of seconds" in line
    campaign = campaign_file(tmp_path, '"geometry.slope_deg" = [35.0, 45.0]', base=scene)
    line = one_line_error(capsys, ["run", campaign])
    assert "c.toml: case geometry.slope_deg = 35.0: outputs.dump_interval = 0.0001 s makes dumps" in line
    assert not (tmp_path / "out").exists()


def test_every_shipped_campaign_loads_within_the_dump_limit():
    from coupling.campaign.config import load_campaign
    from coupling.dem.deck import MAX_DUMP_BYTES, check_dump_volume, dump_volume

    loaded = 0
    for path in sorted((ROOT / "campaigns").glob("*.toml")):
        if "[surge]" in path.read_text():  # a shock-model sweep (wallimpact model), not a DEM campaign
            continue
        for case in load_campaign(path).cases:
            check_dump_volume(case.scene)
            assert sum(dump_volume(case.scene).values()) < 0.2 * MAX_DUMP_BYTES  # the largest: 0.3 GB
        loaded += 1
    assert loaded >= 10
