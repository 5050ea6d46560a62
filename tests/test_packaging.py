"""Packaging and set-up (issue 15): every third-party module the package imports is declared,
rendering imports nothing of the test stack, and the README's commands are CI's. The wheel
itself is built, installed into a clean venv and run from another directory by
tools/wheel_check.sh, which .ci/run calls (it needs the package index, so it is no unit test)."""

import ast
import re
import subprocess
import sys
import tomllib
from importlib.metadata import packages_distributions

from conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
TEST_ONLY = {"mitsuba", "drjit", "pytest", "flip_evaluator", "matplotlib", "jsonschema", "glfw"}


def _names(reqs):
    return {re.split(r"[\s<>=!~\[;]", r, maxsplit=1)[0].lower().replace("_", "-") for r in reqs}


def imported_modules():
    """Top-level modules imported anywhere under vsgl_wgpu/ (absolute imports only)."""
    mods = set()
    for path in (ROOT / "vsgl_wgpu").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module.split(".")[0])
    return mods - set(sys.stdlib_module_names) - {"vsgl_wgpu"}


def test_every_imported_package_is_declared():
    runtime = _names(PYPROJECT["project"]["dependencies"])
    extras = set().union(*map(_names, PYPROJECT["project"]["optional-dependencies"].values()))
    dists = packages_distributions()
    undeclared = {}
    for mod in imported_modules():
        names = {d.lower().replace("_", "-") for d in dists.get(mod, [mod])}
        if not names & (runtime | extras):
            undeclared[mod] = names
    assert not undeclared, undeclared
    assert PYPROJECT["project"]["requires-python"] == ">=3.11"  # wgpu 0.32 needs 3.11
    assert "vsgl-wgpu" in PYPROJECT["project"]["scripts"]


def test_a_render_imports_nothing_of_the_test_stack(tmp_path):
    code = ("import sys; from vsgl_wgpu.apps.cli import main; "
            f"rc = main(['render', 'gltf_demo.glb', '--method', 'vsgl', '--size', '16x12', "
            f"'--out', {str(tmp_path)!r}]); "
            "print(sorted({m.split('.')[0] for m in sys.modules})); sys.exit(rc)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    loaded = set(ast.literal_eval(p.stdout.strip().splitlines()[-1]))
    assert not loaded & TEST_ONLY, loaded & TEST_ONLY
    # and none of them is a runtime dependency
    assert not _names(PYPROJECT["project"]["dependencies"]) & {m.replace("_", "-") for m in TEST_ONLY}


def test_readme_commands_are_ci_and_setup_modes():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```sh\n(.*?)```", readme, re.S).group(1).strip().splitlines()
    render, test = block
    assert render.startswith("tools/setup.sh && ") and "render" in render  # runtime set-up only
    assert test.startswith("tools/setup.sh test && ")
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci[-1] == test  # CI runs exactly the README's test command
    assert any("tools/wheel_check.sh" in line for line in ci)
    setup = (ROOT / "tools" / "setup.sh").read_text()
    # the runtime mode installs the package without extras; only `test` adds them
    assert "spec='.[test,tools]'; else spec='.'" in setup
