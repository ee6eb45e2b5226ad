"""The catalogue ships with the package: a plain (non-editable) wheel installed into a fresh virtual
environment, run from another folder, lists every scenario and runs one.

The fresh environment borrows the test environment's dependencies (drake, numpy, ...) through a .pth file
naming every site-packages folder the test interpreter reads, so nothing is downloaded; it adds the folders
to sys.path without running the .pth hooks in them (the editable install's among them), so drake_hri itself
can only come from the wheel. The wheel is built and installed with uv where the test environment has it (the
README's install does), else with pip; uv writes the bytecode of the installed copy."""

import os
import pathlib
import shutil
import subprocess
import sys
import venv

import pytest

from drake_hri import scenarios

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    uv = shutil.which("uv", path=str(pathlib.Path(sys.executable).parent))
    build = ([uv, "build", "--wheel", "-q", "-o"] if uv
             else [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w"])
    subprocess.run([*build, str(tmp / "dist"), str(ROOT)], check=True, capture_output=True, text=True)
    wheel = next((tmp / "dist").glob("drake_hri-*.whl"))
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    # every site-packages folder this interpreter reads (a venv's own, and one a .pth of it chains to)
    borrowed = [p for p in sys.path if pathlib.Path(p).name in ("site-packages", "dist-packages")]
    pathlib.Path(site, "borrowed_dependencies.pth").write_text("".join(f"{p}\n" for p in borrowed))
    install = ([uv, "pip", "install", "--compile-bytecode"] if uv else [sys.executable, "-m", "pip", "install"])
    subprocess.run([*install, "--python", str(python), "--no-deps", "-q", str(wheel)], check=True,
                   capture_output=True, text=True)
    return env_dir, tmp


def _run(env_dir, cwd, *args):
    env = {k: v for k, v in os.environ.items() if k != "DRAKE_HRI_SCENARIO_PATH"}
    return subprocess.run([str(env_dir / "bin" / "drake-hri"), *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_wheel_lists_every_scenario_and_runs_hover(wheel_env):
    env_dir, tmp = wheel_env
    where = subprocess.run([str(env_dir / "bin" / "python"), "-c", "import drake_hri; print(drake_hri.__file__)"],
                           cwd=tmp, capture_output=True, text=True, check=True).stdout
    assert str(ROOT) not in where  # the installed copy, not the source tree
    listing = _run(env_dir, tmp, "list")
    assert listing.returncode == 0, listing.stderr
    for name in scenarios.catalog():
        assert name in listing.stdout, name
    done = _run(env_dir, tmp, "run", "hover", "--out", str(tmp / "out"), "--no-replay", "--set",
                "{duration_s: 0.5}")
    assert done.returncode == 0, done.stderr
    assert (tmp / "out" / "metrics.json").exists()


def test_user_scenarios_are_found_on_the_scenario_path(wheel_env, tmp_path):
    env_dir, _ = wheel_env
    (tmp_path / "mine.yaml").write_text(
        "my_hover:\n  description: mine\n  duration_s: 0.2\n  vehicles:\n"
        "    q: {vehicle: !Preset {name: thesis_table_2_1}, controller: !HoverCommand {}}\n"
        "  analysis: !HoverDrift {}\n")
    env = dict(os.environ, DRAKE_HRI_SCENARIO_PATH=str(tmp_path))
    done = subprocess.run([str(env_dir / "bin" / "drake-hri"), "run", "my_hover", "--out", str(tmp_path / "o"),
                           "--no-replay"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
