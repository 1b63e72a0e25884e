"""The layers of docs/architecture.md, checked: the import contracts of pyproject.toml
(import-linter), no import cycles, and the public API.
"""

import importlib
import os
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import taskmatrix

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).parent / "lint-imports"


def lint_imports(*args: str, cwd: Path = ROOT, env: dict[str, str] | None = None):
    return subprocess.run([str(LINT), "--no-cache", *args], cwd=cwd, capture_output=True,
                          text=True, check=False, env=env)


def test_import_contracts_hold():
    result = lint_imports()
    assert result.returncode == 0, result.stdout + result.stderr
    assert "broken" not in result.stdout.lower() or "0 broken" in result.stdout.lower()


def test_no_import_cycle_between_taskmatrix_modules():
    # pyproject.toml's "acyclic" contract: no cycle between the children of any package of
    # taskmatrix (taskmatrix.cli <-> taskmatrix.viz, taskmatrix.mdm.spec <-> .machine, ...)
    result = lint_imports("--contract", "acyclic")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 kept, 0 broken" in result.stdout, result.stdout


def test_the_cycle_check_sees_imports_inside_functions(tmp_path):
    # the same kind of contract on a package whose only cycle is hidden in a function, as
    # taskmatrix's two were: it must be found
    package = tmp_path / "cyclic"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "low.py").write_text(textwrap.dedent("""\
        def late():
            from cyclic.high import HIGH
            return HIGH
        """))
    (package / "high.py").write_text("from cyclic.low import late\nHIGH = 1\n")
    (tmp_path / ".importlinter").write_text(textwrap.dedent("""\
        [importlinter]
        root_package = cyclic

        [importlinter:contract:acyclic]
        name = no cycles
        type = acyclic_siblings
        ancestors = cyclic
        """))
    env = os.environ | {"PYTHONPATH": str(tmp_path)}
    result = lint_imports(cwd=tmp_path, env=env)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "No cycles are allowed in cyclic" in result.stdout
    assert ".low -> .high" in result.stdout or ".high -> .low" in result.stdout


def test_world_and_skill_interfaces_load_without_pinocchio():
    code = (
        "import sys\n"
        "import taskmatrix.world, taskmatrix.world.state, taskmatrix.skills.interfaces\n"
        "bad = [m for m in ('pinocchio', 'coal', 'taskmatrix.robot') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_module_imports_and_all_names_exist():
    for info in pkgutil.walk_packages(taskmatrix.__path__, "taskmatrix."):
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            assert hasattr(module, name), f"{info.name}.__all__ names missing '{name}'"
