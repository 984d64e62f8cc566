"""The project's layout rules (docs/design.md, "Layout") and the two-command set-up."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("perception", "modeling", "planning", "sim")
#: The floor: geometry and files, which every package may import and which imports nothing
#: of graspsense itself.
FLOOR = "modeling.base"
# who may import whom: data flows one way (docs/design.md, "The data flow"). The command
# line and the closed loop's composition root (the live workcell and the recorded run as
# the agent's worlds) are the places that wire the stages together, so they alone of
# planning may import perception and sim; the viewer reads a whole recorded run (its
# touches and ground truth, in perception's run format) beside the models, and so does
# the refold bench, which measures a run's models as explore does.
FORBIDDEN = {
    "perception": {"sim", "planning", "modeling"},
    "modeling": {"sim", "planning", "perception"},
    "planning": {"perception", "sim"},
    "sim": {"planning"},
}
ORCHESTRATION = ("planning/cli", "planning/loop/explore.py", "planning/loop/worlds.py",
                 "planning/loop/viewer.py", "planning/loop/refold.py")


def _modules(pkg: str):
    """Every module of a package, sub-packages included."""
    return sorted((ROOT / pkg).rglob("*.py"))


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _imports(path: Path) -> set[str]:
    """The graspsense modules a file imports, as dotted paths without ``graspsense.``."""
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.level:
                raise AssertionError(f"{_rel(path)}: relative import (use graspsense.*)")
            out.add(node.module)
    return {m.removeprefix("graspsense.") for m in out if m.startswith("graspsense.")}


def _package_of(module: str) -> str:
    return module.split(".")[0]


def test_nothing_imports_the_bare_top_level_names():
    """The four packages install under graspsense.*: nobody imports ``perception`` &c."""
    for pkg in PACKAGES:
        for f in _modules(pkg) + sorted((ROOT / "tests").rglob("*.py")):
            tree = ast.parse(f.read_text())
            for node in ast.walk(tree):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                         [node.module] if isinstance(node, ast.ImportFrom) and node.module
                         else [])
                bad = [n for n in names if n.split(".")[0] in PACKAGES]
                assert not bad, f"{_rel(f)} imports {bad} (use graspsense.{bad[0]})"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_data_flows_one_way(pkg):
    for f in _modules(pkg):
        if _rel(f).startswith(ORCHESTRATION):
            continue
        mods = {m for m in _imports(f) if not m.startswith(FLOOR)}
        bad = {m for m in mods if _package_of(m) in FORBIDDEN[pkg]}
        assert not bad, f"{_rel(f)} imports {sorted(bad)}"


def test_the_floor_imports_nothing_of_graspsense():
    floor = ROOT / FLOOR.replace(".", "/")
    assert (floor / "__init__.py").exists()
    for f in sorted(floor.rglob("*.py")):
        bad = {m for m in _imports(f) if not m.startswith(FLOOR)}
        assert not bad, f"{_rel(f)} is in the floor and imports {sorted(bad)}"


def test_every_module_has_its_test_file():
    """tests/ mirrors the package tree: modeling/spatial/touch.py is tested in
    tests/modeling/spatial/test_touch.py."""
    for pkg in PACKAGES:
        for f in _modules(pkg):
            if f.name in ("__init__.py", "tolerances.py"):
                continue
            rel = f.relative_to(ROOT)
            want = ROOT / "tests" / rel.parent / f"test_{rel.name}"
            assert want.exists(), f"no tests for {_rel(f)} (expected {_rel(want)})"


def test_every_package_is_installed():
    """pyproject.toml lists each sub-package (a folder with __init__.py) under graspsense."""
    import tomllib

    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {"graspsense." + ".".join(d.parent.relative_to(ROOT).parts)
             for pkg in PACKAGES for d in (ROOT / pkg).rglob("__init__.py")}
    assert set(conf["packages"]) == found
    assert conf["package-dir"] == {f"graspsense.{p}": p for p in PACKAGES}


def test_no_print_or_assert_in_library_code():
    for pkg in PACKAGES:
        for f in _modules(pkg):
            if _rel(f).startswith("planning/cli"):
                continue
            tree = ast.parse(f.read_text())
            for node in ast.walk(tree):
                assert not isinstance(node, ast.Assert), f"assert in {_rel(f)}:{node.lineno}"
                if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "print":
                    raise AssertionError(f"print in {_rel(f)}:{node.lineno}")


def test_readme_has_the_two_commands_and_ci_runs_the_test_one():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Quickstart.*?```(?:bash|sh)?\n(.*?)```", readme, re.S)
    assert block, "README needs a Quickstart with a code block"
    cmds = [ln.strip() for ln in block.group(1).splitlines()
            if ln.strip() and not ln.strip().startswith("#")]
    assert cmds == ["make demo", "make test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^make test$", ci, re.M)
    makefile = (ROOT / "Makefile").read_text()
    assert "scripts/setup.sh" in makefile and "libusb" in (ROOT / "scripts/setup.sh").read_text()


def test_nothing_points_outside_the_repository():
    """The design is docs/design.md; no file refers to one outside the clone."""
    for f in [ROOT / "README.md", ROOT / "datasets" / "README.md",
              *(p for pkg in (*PACKAGES, "tests") for p in (ROOT / pkg).rglob("*.py"))]:
        text = f.read_text()
        outside = ("../" + "shared", "DESIGN" + ".md")  # spelt so, this file passes too
        assert not any(o in text for o in outside), _rel(f)


def test_every_name_the_design_cites_exists():
    """docs/design.md names the module (and function) behind each stage: each dotted
    name in backticks that starts with a package resolves to a module or an attribute."""
    import importlib

    text = (ROOT / "docs" / "design.md").read_text()
    names = set(re.findall(r"`((?:graspsense\.)?(?:modeling|perception|planning|sim)"
                           r"(?:\.\w+)+)`", text))
    assert len(names) > 40
    for name in sorted(names):
        parts = name.removeprefix("graspsense.").split(".")
        for k in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module("graspsense." + ".".join(parts[:k]))
            except ImportError:
                continue
            for attr in parts[k:]:
                obj = getattr(obj, attr, None)
                assert obj is not None, f"docs/design.md cites {name}, which does not exist"
            break
        else:
            raise AssertionError(f"docs/design.md cites {name}, which does not exist")


def test_modules_and_functions_stay_small():
    """No module of the four packages over 600 lines, no function over 80."""
    for pkg in PACKAGES:
        for f in _modules(pkg):
            text = f.read_text()
            assert len(text.splitlines()) <= 600, f"{_rel(f)}: {len(text.splitlines())} lines"
            for node in ast.walk(ast.parse(text)):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    n = node.end_lineno - node.lineno + 1
                    assert n <= 80, f"{_rel(f)}:{node.lineno} {node.name} is {n} lines"
