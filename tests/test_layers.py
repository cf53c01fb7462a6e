"""The data flows one way: every import of the package is read and checked against the layer order."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Layers of ``coupling`` from the bottom up; a module may import its own layer and those below it.
LAYERS = ["base", "dem", "fields", "depthavg", "analysis", "campaign", "study", "cli"]
#: The depth-averaged tier is an engine beside the DEM: of the DEM layer it may read the scene and the case folder only
#: (it calls no LIGGGHTS, writes no deck), and of the fields layer it writes what the DEM's conversion writes.
DEPTHAVG_FROM_DEM = {"coupling.dem.scene", "coupling.dem.casedir"}
#: The modules of shockmodel that the layers upstream of the model may use (constants and variable tables).
SHOCKMODEL_LEAVES = {"shockmodel.constants", "shockmodel.variables"}


def layer_of(module: str) -> str | None:
    """The layer of a ``coupling`` module, by its dotted name."""
    parts = module.split(".")
    if parts[0] != "coupling":
        return None
    if len(parts) == 1 or parts[1] in ("records", "atomic", "provenance"):
        return "base"
    return parts[1] if parts[1] in LAYERS else "unknown"


def module_name(path: Path) -> str:
    relative = path.relative_to(ROOT).with_suffix("")
    parts = list(relative.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """Every module imported by a file, at any depth (function-level imports included)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import"
            found.append((node.lineno, node.module))
    return found


def package_files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def test_every_coupling_module_has_a_known_layer():
    for path in package_files("coupling"):
        assert layer_of(module_name(path)) in LAYERS, f"{path}: not in a layer ({', '.join(LAYERS)})"


@pytest.mark.parametrize("path", package_files("coupling"), ids=lambda p: str(p.relative_to(ROOT)))
def test_coupling_imports_point_down_the_flow_only(path):
    mine = LAYERS.index(layer_of(module_name(path)))
    for line, name in imports(path):
        layer = layer_of(name)
        if layer is not None:
            assert LAYERS.index(layer) <= mine, (
                f"{path.relative_to(ROOT)}:{line}: {module_name(path)} ({LAYERS[mine]}) imports {name} ({layer}), "
                f"which is above it"
            )
        if LAYERS[mine] == "depthavg" and layer == "dem":
            assert name in DEPTHAVG_FROM_DEM, (
                f"{path.relative_to(ROOT)}:{line}: the depth-averaged tier reads only {sorted(DEPTHAVG_FROM_DEM)} "
                f"of the DEM layer, not {name}"
            )
        if name.split(".")[0] == "shockmodel" and LAYERS[mine] in ("base", "dem", "fields"):
            assert name in SHOCKMODEL_LEAVES, (
                f"{path.relative_to(ROOT)}:{line}: {LAYERS[mine]} is upstream of the model; "
                f"it may use only {sorted(SHOCKMODEL_LEAVES)}, not {name}"
            )


@pytest.mark.parametrize(
    "path", package_files("shockmodel") + package_files("liggghts_inputs"), ids=lambda p: str(p.relative_to(ROOT))
)
def test_shockmodel_and_the_templates_import_nothing_of_coupling(path):
    for line, name in imports(path):
        assert name.split(".")[0] != "coupling", f"{path.relative_to(ROOT)}:{line}: imports {name}"


def test_the_checker_sees_a_wrong_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from coupling.campaign.config import load_campaign\n")
    assert (2, "coupling.campaign.config") in imports(bad)
    assert LAYERS.index(layer_of("coupling.campaign.config")) > LAYERS.index(layer_of("coupling.fields.convert"))
    assert LAYERS.index(layer_of("coupling.depthavg.tier")) > LAYERS.index(layer_of("coupling.fields.convert"))
    assert LAYERS.index(layer_of("coupling.depthavg.tier")) < LAYERS.index(layer_of("coupling.study.study"))
    assert LAYERS.index(layer_of("coupling.campaign.process")) < LAYERS.index(layer_of("coupling.study.study"))
    assert LAYERS.index(layer_of("coupling.study.design")) < LAYERS.index(layer_of("coupling.cli"))


def test_the_checker_sees_an_import_of_the_study_from_below(tmp_path):
    """The study reads finished campaigns: a campaign or an analysis module that imports it points up."""
    bad = tmp_path / "bad.py"
    bad.write_text("from coupling.study.study import write_table\n")
    ((_, name),) = imports(bad)
    for below in ("coupling.analysis.figures", "coupling.campaign.assemble"):
        assert LAYERS.index(layer_of(name)) > LAYERS.index(layer_of(below))
