"""The user's page and the reference pages: links resolve inside the repository, generated pages match the code."""

import re
from pathlib import Path

import pytest

from coupling.dem.scene import Scene
from coupling.records import describe_markdown

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _relative_links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)  # code blocks hold commands, not links
    return [t for t in LINK.findall(text) if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_repository(page):
    for target in _relative_links(page):
        path = (page.parent / target.split("#")[0]).resolve()
        assert path.is_relative_to(ROOT), f"{page.name} links outside the repository: {target}"
        assert path.exists(), f"{page.name} links to a missing file: {target}"


def test_the_link_check_sees_a_broken_link(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("[a](missing.md) [b](https://example.org) ```\n[c](also_missing.md)\n```")
    assert _relative_links(page) == ["missing.md"]


def test_readme_is_a_users_page():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    for section in ("## Two commands", "## What the demo writes", "## Recipes"):
        assert section in text
    assert "../shared" not in text and "field notes" not in text.lower()
    assert "EPJ Web of Conferences" in text  # the seed paper cited in full


def test_the_scene_reference_is_the_one_the_code_generates():
    assert (ROOT / "docs" / "scene-keys.md").read_text() == describe_markdown(Scene, "Scene keys"), (
        "docs/scene-keys.md is stale: regenerate it with `wallimpact scene-keys --markdown > docs/scene-keys.md`"
    )


#: A documented command line of ``wallimpact design`` (in a code block or inline code), up to its end or a comment.
DESIGN_COMMAND = re.compile(r"wallimpact design(?P<args> +--[^`#\n]*)")


def design_commands(text: str) -> list[str]:
    """Every concrete ``wallimpact design`` command of a page (placeholders such as ``H`` or ``[...]``: left out)."""
    found = [m["args"].strip() for m in DESIGN_COMMAND.finditer(text)]
    return [args for args in found if not re.search(r"\[|\s[A-Z]+(\s|$)", args)]


def test_the_design_command_finder_sees_concrete_commands_only():
    text = (
        "```sh\nwallimpact design --h 0.1 --u 3 --json   # a comment\n```\n"
        "`wallimpact design --h H --u U` and `wallimpact design --m-tot 40 [--d50 0.01]` and "
        "`wallimpact design --scene a.toml --mu-b 0.33` prints"
    )
    assert design_commands(text) == ["--h 0.1 --u 3 --json", "--scene a.toml --mu-b 0.33"]


@pytest.mark.parametrize(
    ("page", "args"),
    [(page, args) for page in PAGES for args in design_commands(page.read_text())],
    ids=lambda v: str(v.relative_to(ROOT)) if isinstance(v, Path) else v,
)
def test_every_documented_design_command_runs(page, args, monkeypatch, capsys):
    """A design command a page tells its reader to type succeeds (exit 0) as written, from the repository's root."""
    from coupling.cli import main

    monkeypatch.chdir(ROOT)
    status = main(["-q", "design", *args.split()])
    assert status == 0, f"{page.name}: wallimpact design {args}: {capsys.readouterr().err}"


def test_the_readmes_sweep_of_your_own_validates_as_written(tmp_path):
    """The README's first recipe, saved as it says (campaigns/my_sweep.toml), is a valid campaign.

    It swept ``release.mass = [20, 40]`` on impact_small, whose release box holds at most 21 kg: exit 2.
    """
    from coupling.campaign.config import load_campaign

    text = (ROOT / "README.md").read_text()
    snippet = re.search(r"```toml\n(# my_sweep\.toml\n.*?)```", text, flags=re.S)
    assert snippet, "the README's sweep recipe (a toml block starting '# my_sweep.toml') is gone"
    (tmp_path / "campaigns").mkdir()
    (tmp_path / "campaigns" / "scenes").symlink_to(ROOT / "campaigns" / "scenes")
    (tmp_path / "campaigns" / "my_sweep.toml").write_text(snippet[1])
    campaign = load_campaign(tmp_path / "campaigns" / "my_sweep.toml", output=tmp_path / "out")
    assert len(campaign.cases) > 0
