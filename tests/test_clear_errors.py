"""Clear errors on every path: a missing extra is named, an unknown task lists the known ones, a flag out of range
names the flag, no command writes into results/ or docs/, and --help imports nothing heavy."""

from __future__ import annotations

import subprocess
import sys

import pytest

from agents.cli.errors import EXIT_BAD_INPUT

_BLOCKED = """
import sys
for name in {blocked!r}:
    sys.modules[name] = None  # import raises ModuleNotFoundError, as on the base install
from agents.cli.{module} import main
sys.exit(main({argv!r}))
"""


@pytest.mark.parametrize(("module", "argv", "blocked", "extra"), [
    ("train", ["--algo", "sac", "--env", "constrained_envs/WallPolish-v0", "--timesteps", "10"],
     ["torch", "stable_baselines3"], "train"),
    ("reproduce", ["--only", "FreeMotion"], ["pandas"], "train"),
    ("evaluate", ["--policies", "pd", "--tasks", "FreeMotion", "--video"], ["imageio_ffmpeg", "imageio"], "video"),
])
def test_a_missing_extra_is_named_in_one_line(module, argv, blocked, extra, tmp_path):
    code = _BLOCKED.format(blocked=blocked, module=module, argv=argv)
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("pybullet build time")]
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    (line,) = lines
    assert line.startswith(f"error: constrained-{module} needs ") and f"constrained-envs[{extra}]" in line, line
    assert not list(tmp_path.iterdir())  # nothing written


def test_an_unknown_task_of_a_controller_lists_the_known_ones():
    from baselines import make_controller

    with pytest.raises(ValueError, match=r"unknown task 'WallPolsh'; known: \['WallPolish', "):
        make_controller("parra_vega_force", task="WallPolsh")


@pytest.mark.parametrize(("module", "argv", "flag"), [
    ("train", ["--algo", "sac", "--env", "constrained_envs/WallPolish-v0", "--timesteps", "-5"], "--timesteps"),
    ("train", ["--algo", "sac", "--env", "constrained_envs/WallPolish-v0", "--seed", "-1"], "--seed"),
    ("evaluate", ["--policies", "pd", "--episodes", "0"], "--episodes"),
    ("evaluate", ["--policies", "pd", "--video-size", "10x10"], "--video-size"),
    ("compare", ["--workers", "two"], "--workers"),
])
def test_a_flag_out_of_range_names_the_flag(module, argv, flag, capsys):
    import importlib

    main = importlib.import_module(f"agents.cli.{module}").main
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == EXIT_BAD_INPUT
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"error: argument {flag}: "), line


@pytest.mark.parametrize(("module", "argv"), [
    ("evaluate", ["--policies", "pd", "--tasks", "FreeMotion", "--out", "results/eval"]),
    ("compare", ["--skip-training", "--out", "docs/main"]),
    ("reproduce", ["--out", "results/reproduce_again"]),
    ("study", ["tiny", "--out", "results/study/mine"]),
    ("train", ["--algo", "sac", "--env", "constrained_envs/WallPolish-v0", "--run-dir", "results/sac"]),
])
def test_no_command_writes_into_the_committed_folders(module, argv, tmp_path, monkeypatch, capsys):
    import importlib

    monkeypatch.chdir(tmp_path)
    assert importlib.import_module(f"agents.cli.{module}").main(argv) == EXIT_BAD_INPUT
    (line,) = capsys.readouterr().err.splitlines()
    assert "which holds committed files that only --update-committed writes" in line, line
    assert not list(tmp_path.iterdir())


_HELP = """
import sys
from agents.cli.{module} import main
try:
    main(["--help"])
except SystemExit:
    pass
print(",".join(m for m in ("torch", "stable_baselines3", "ray", "pandas", "matplotlib") if m in sys.modules))
"""


@pytest.mark.parametrize("module", ["train", "evaluate", "compare", "reproduce", "study"])
def test_help_imports_no_heavy_library(module):
    proc = subprocess.run([sys.executable, "-c", _HELP.format(module=module)], capture_output=True, text=True,
                          timeout=120, check=True)
    assert proc.stdout.splitlines()[-1] == "", f"--help of {module} imported {proc.stdout.splitlines()[-1]}"
