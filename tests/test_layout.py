"""The project's layout rules (DESIGN.md sections 2 and 3) and the two-command set-up."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("perception", "modeling", "planning", "sim")
# who may import whom: data flows one way (DESIGN.md section 2). The command line is the
# one place that wires the stages together (it reads sensor files and hands arrays on),
# so planning/cli.py and the closed loop's composition root planning/explore.py (the live
# workcell and the recorded run as the agent's worlds) alone may import perception and sim.
FORBIDDEN = {
    "perception": {"sim", "planning", "modeling"},
    "modeling": {"sim", "planning", "perception"},
    "planning": {"perception", "sim"},
    "sim": {"planning"},
}
ORCHESTRATION = {"cli.py", "explore.py"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("pkg", PACKAGES)
def test_data_flows_one_way(pkg):
    for f in (ROOT / pkg).glob("*.py"):
        if pkg == "planning" and f.name in ORCHESTRATION:
            continue
        bad = _imports(f) & FORBIDDEN[pkg]
        assert not bad, f"{f.relative_to(ROOT)} imports {bad}"


def test_every_module_has_its_test_file():
    for pkg in PACKAGES:
        for f in (ROOT / pkg).glob("*.py"):
            if f.name in ("__init__.py", "tolerances.py"):
                continue
            assert (ROOT / "tests" / f"test_{f.stem}.py").exists(), f"no tests for {f}"


def test_no_print_or_assert_in_library_code():
    for pkg in PACKAGES:
        for f in (ROOT / pkg).glob("*.py"):
            if f.name == "cli.py":
                continue
            tree = ast.parse(f.read_text())
            for node in ast.walk(tree):
                assert not isinstance(node, ast.Assert), f"assert in {f.name}:{node.lineno}"
                if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "print":
                    raise AssertionError(f"print in {f.name}:{node.lineno}")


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
