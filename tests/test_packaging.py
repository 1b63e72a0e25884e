"""taskmatrix as a user installs it: built into a wheel, installed (not editable) into a new
virtual environment outside the checkout, run by name from there (the slow tests); and the
lookup of the bundled examples by name, from the checkout.

The wheel is built from a copy of what the build reads (``pyproject.toml``, ``README.md``,
``src/`` and the top-level ``examples`` link), so that no ``build/`` left in the checkout
can put files into it. The new environment gets the dependencies from the environment the
tests run in (no 300 MB download): a ``.pth`` file adds that environment's site-packages and
runs its ``.pth`` files (cmeel's, which puts Pinocchio on the path), all but taskmatrix's own
(the editable install's). Nothing of the checkout is on its path: the commands run in a
temporary folder, without ``PYTHONPATH``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from conftest import ROOT

DEPS_MODULE = '''\
"""Dependencies of the test's environment, without the taskmatrix installed there."""
import os
import site
import sys

DEPS = {deps!r}
sys.path.append(DEPS)
for name in sorted(os.listdir(DEPS)):
    if name.endswith(".pth") and "taskmatrix" not in name:
        site.addpackage(DEPS, name, set(sys.path))
'''


def _run(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kwargs)


def test_bundled_examples_are_found_by_name_and_only_by_name():
    from taskmatrix.bundled import example_names, examples_dir, find_example

    folder = ROOT / "src" / "taskmatrix" / "examples"
    assert examples_dir() == folder and examples_dir("scenes") == folder / "scenes"
    assert example_names("mtm") == sorted(p.stem for p in (folder / "mtm").glob("*.mtm"))
    assert "living_room" in example_names("scenes") and "pick_up" in example_names("programs")
    assert find_example("programs", "pick_up") == folder / "programs" / "pick_up.yaml"
    assert find_example("programs", "pick_up.yaml") == folder / "programs" / "pick_up.yaml"
    for name in ("juggle", "", ".yaml", "../programs/pick_up", "programs/pick_up", "/pick_up"):
        assert find_example("programs", name) is None, name
    assert find_example("scenes", "pick_up") is None, "each kind in its own folder"


def test_check_and_run_take_bundled_names(capsys):
    from taskmatrix.cli import main

    assert main(["check", "living_room", "pick_up", "grasp_ball", "alex", "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert [f["kind"] for f in files] == ["scene", "behaviour", "behaviour", "robot profile"]
    assert main(["check", "nowhere"]) == 2
    assert capsys.readouterr().err == "taskmatrix check: nowhere: no such file\n"
    assert main(["run", "pick_upp", "--robot", "talos", "--scene", "living_room"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("taskmatrix run: FILE: no behaviour file or bundled program "
                          "'pick_upp'; bundled programs: ") and err.count("\n") == 1
    assert "pick_up" in err
    assert main(["run", "nowhere.yaml", "--robot", "talos", "--scene", "living_room"]) == 2
    assert "nowhere.yaml: no such file" in capsys.readouterr().err, "a path stays a path"


def test_bench_runs_from_the_checkout():
    from taskmatrix.cli import bench_runner

    runner = bench_runner()
    assert Path(runner.__file__) == ROOT / "bench" / "runner.py"


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """A new virtual environment with the wheel installed; its paths and environment."""
    tmp = tmp_path_factory.mktemp("packaging")
    source = tmp / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    assert (ROOT / "examples").is_symlink(), "the checkout's examples/ links into the package"
    os.symlink(os.readlink(ROOT / "examples"), source / "examples")

    dist = tmp / "dist"
    build = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", str(source), "-w",
                  str(dist)], cwd=tmp)
    assert build.returncode == 0, build.stdout + build.stderr
    output = (build.stdout + build.stderr).lower()
    assert "deprecat" not in output and "warning" not in output, build.stdout + build.stderr
    (wheel,) = dist.glob("taskmatrix-*.whl")

    venv = tmp / "venv"
    made = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    assert made.returncode == 0, made.stderr
    python = venv / "bin" / "python"
    install = _run([sys.executable, "-m", "pip", "--python", str(python), "install",
                    "--no-deps", "--no-index", str(wheel)], cwd=tmp)
    assert install.returncode == 0, install.stdout + install.stderr
    assert "warning" not in (install.stdout + install.stderr).lower(), install.stderr
    site_packages = Path(_run([str(python), "-c", "import sysconfig; "
                               "print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    deps = sysconfig.get_paths()["purelib"]
    (site_packages / "_taskmatrix_test_deps.py").write_text(DEPS_MODULE.format(deps=deps))
    (site_packages / "_taskmatrix_test_deps.pth").write_text("import _taskmatrix_test_deps\n")

    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    work = tmp / "work"
    work.mkdir()
    return {"venv": venv, "python": python, "site_packages": site_packages, "env": env,
            "work": work, "wheel": wheel}


def taskmatrix(installed: dict, *args: str) -> subprocess.CompletedProcess:
    """The installed ``taskmatrix`` console command, run outside the checkout."""
    return _run([str(installed["venv"] / "bin" / "taskmatrix"), *args],
                cwd=installed["work"], env=installed["env"])


@pytest.mark.slow
def test_the_wheel_holds_the_bundled_examples(installed):
    import zipfile

    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    for kind, suffix in (("scenes", "yaml"), ("programs", "yaml"), ("tasks", "yaml"),
                         ("mtm", "mtm")):
        shipped = {n for n in names if n.startswith(f"taskmatrix/examples/{kind}/")}
        in_checkout = {f"taskmatrix/examples/{kind}/{p.name}"
                       for p in (ROOT / "src" / "taskmatrix" / "examples" / kind).glob(
                           f"*.{suffix}")}
        assert in_checkout and shipped == in_checkout, kind
    fitted = ROOT / "src" / "taskmatrix" / "skills" / "pinocchio" / "fitted"
    in_checkout = {f"taskmatrix/skills/pinocchio/fitted/{p.relative_to(fitted)}"
                   for p in fitted.rglob("*.npz")}
    assert in_checkout and {n for n in names if "/fitted/" in n} == in_checkout, "fitted"
    metadata = zipfile.ZipFile(installed["wheel"]).read(
        "taskmatrix-0.1.0.dist-info/METADATA").decode()
    assert "License-Expression: BSD-3-Clause" in metadata


@pytest.mark.slow
def test_the_installed_package_is_the_one_imported(installed):
    probe = ("import importlib.util, json, sys, taskmatrix; "
             "print(json.dumps({'file': taskmatrix.__file__, 'path': sys.path, "
             "'bench': importlib.util.find_spec('bench') is not None, "
             "'pinocchio': importlib.util.find_spec('pinocchio') is not None}))")
    out = _run([str(installed["python"]), "-c", probe], cwd=installed["work"],
               env=installed["env"])
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout)
    assert Path(found["file"]).is_relative_to(installed["site_packages"])
    holders = [p for p in found["path"] if (Path(p) / "taskmatrix" / "__init__.py").is_file()]
    assert [Path(p) for p in holders] == [installed["site_packages"]], holders
    assert str(ROOT / "src") not in found["path"] and str(ROOT) not in found["path"]
    assert not found["bench"], "no checkout's bench/ on the path"
    assert found["pinocchio"], "the dependencies are reachable"


@pytest.mark.slow
@pytest.mark.parametrize("args", [
    ["demo", "pick_up", "--robot", "talos", "--json"],
    ["run", "pick_up", "--robot", "talos", "--scene", "living_room", "--json", "--record",
     "rec"],
], ids=["demo", "run-by-name"])
def test_a_bundled_program_runs_by_name(installed, args, tmp_path):
    """... and a new user's first run fits nothing: the bundled robot's collision balls and
    pair tables come with the wheel (the user's cache, empty here, stays empty)."""
    cache = tmp_path / "cache"
    out = _run([str(installed["venv"] / "bin" / "taskmatrix"), *args], cwd=installed["work"],
               env={**installed["env"], "TASKMATRIX_CACHE": str(cache)})
    assert out.returncode == 0, out.stderr
    assert "fitting" not in out.stderr, out.stderr
    assert not list(cache.glob("spheres/**/*.npz")), "fitted anew: the shipped fits unused"
    payload = json.loads(out.stdout)
    assert payload["status"] == "complete"
    program, scene = Path(payload["program"]), Path(payload["scene"])
    bundled = installed["site_packages"] / "taskmatrix" / "examples"
    assert program == bundled / "programs" / "pick_up.yaml"
    assert scene == bundled / "scenes" / "living_room.yaml"
    if "--record" in args:
        script = (installed["site_packages"] / "taskmatrix" / "viz" / "static" / "replay.js")
        replay = installed["work"] / payload["replay"]  # --record rec: in the work folder
        assert script.read_text()[:500] in replay.read_text(), \
            "the replay page is made of the viewer's static files"


@pytest.mark.slow
def test_check_and_compile_bundled_examples_by_name(installed):
    out = taskmatrix(installed, "check", "living_room", "kitchen", "pick_up", "grasp_ball",
                     "--json")
    assert out.returncode == 0, out.stderr
    kinds = [f["kind"] for f in json.loads(out.stdout)["files"]]
    assert kinds == ["scene", "scene", "behaviour", "behaviour"]
    out = taskmatrix(installed, "mtm", "--compile", "ball_to_shelf", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["machine"] == "ball_to_shelf"


@pytest.mark.slow
def test_bench_says_it_needs_a_checkout(installed):
    out = taskmatrix(installed, "bench", "--quick", "ik")
    assert out.returncode == 2
    assert out.stdout == ""
    assert out.stderr.count("\n") == 1
    assert out.stderr.startswith("taskmatrix bench: the benchmarks (bench/) are in the "
                                 "source checkout"), out.stderr
    assert "pip install -e ." in out.stderr
