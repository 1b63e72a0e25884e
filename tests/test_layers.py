"""The layering of DESIGN.md, checked: import contracts (import-linter) and the public API."""

import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import taskmatrix

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_hold():
    lint = Path(sys.executable).parent / "lint-imports"
    result = subprocess.run([str(lint), "--no-cache"], cwd=ROOT, capture_output=True,
                            text=True, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "broken" not in result.stdout.lower() or "0 broken" in result.stdout.lower()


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
