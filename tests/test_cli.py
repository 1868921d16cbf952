"""The console scripts: declared entry points, runs from any directory, bad input -> status 2 and one line."""

from __future__ import annotations

import importlib
import subprocess
import sysconfig
from importlib.metadata import distribution
from pathlib import Path

import pytest

from agents.cli.errors import EXIT_BAD_INPUT, exits_on_bad_input

#: Console script -> module with ``main`` (constrained-train: agents/cli/train.py).
COMMANDS = {
    "constrained-train": "agents.cli.train",
    "constrained-evaluate": "agents.cli.evaluate",
    "constrained-compare": "agents.cli.compare",
    "constrained-reproduce": "agents.cli.reproduce",
    "constrained-bench": "agents.cli.bench",
    "constrained-study": "agents.cli.study",
    "constrained-reproduce-panda": "agents.cli.reproduce_panda",
}
#: The commands of this test module's scope (train has its own tests).
OWN = ("constrained-evaluate", "constrained-compare", "constrained-reproduce", "constrained-bench",
       "constrained-reproduce-panda")
#: pybullet prints this banner on stderr when it is imported (C code, not ours).
PYBULLET_BANNER = "pybullet build time:"


def _script(name: str) -> Path:
    return Path(sysconfig.get_path("scripts")) / name


def _run(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(_script(name)), *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if not line.startswith(PYBULLET_BANNER)]


def test_entry_points_are_declared_for_every_command():
    eps = {ep.name: ep for ep in distribution("constrained-envs").entry_points if ep.group == "console_scripts"}
    assert {name: ep.value for name, ep in eps.items()} == {name: f"{mod}:main" for name, mod in COMMANDS.items()}
    for name in OWN:
        assert eps[name].load() is importlib.import_module(COMMANDS[name]).main


@pytest.mark.parametrize("name", OWN)
def test_help_works_from_another_directory(name, tmp_path):
    proc = _run(name, "--help", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "relative to the current directory" in " ".join(proc.stdout.split())  # where the outputs go
    assert not list(tmp_path.iterdir())  # --help writes nothing


def test_evaluate_runs_from_another_directory_and_writes_under_it(tmp_path):
    proc = _run("constrained-evaluate", "--policies", "pd", "--tasks", "PayloadTracking", "--no-progress",
                "--no-plots", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "runs" / "eval" / "episodes.csv").read_text().count("\n") == 2  # header + 1 episode
    assert not (tmp_path / "results").exists()  # the default output is under runs/, never results/


def _run_dir_with_config(tmp_path: Path, text: str) -> Path:
    run_dir = tmp_path / "runs" / "sac" / "WallPolish_0"
    run_dir.mkdir(parents=True)
    (run_dir / "model.zip").write_bytes(b"")
    (run_dir / "config.yaml").write_text(text)
    return run_dir


@pytest.mark.parametrize("case, name, args, match", [
    ("unknown controller", "constrained-evaluate", ["--policies", "no_such_controller"], "unknown policy"),
    ("unknown env", "constrained-evaluate", ["--policies", "pd", "--tasks", "constrained_envs/Nope-v0"],
     "unknown task 'constrained_envs/Nope-v0'"),
    ("YAML syntax", "constrained-evaluate", ["--policies", "RUN", "--tasks", "WallPolish"],
     "config.yaml is not valid YAML"),
    ("YAML python tag", "constrained-evaluate", ["--policies", "RUN", "--tasks", "WallPolish"],
     "could not determine a constructor for the tag"),
    ("unknown scenario", "constrained-compare", ["--scenario", "windy", "--skip-training"], "unknown scenario"),
    ("bad workers", "constrained-compare", ["--workers", "0", "--skip-training"],
     "argument --workers: must be an integer >= 1, got 0"),
    ("bad workers", "constrained-reproduce", ["--workers", "0"], "argument --workers: must be an integer >= 1, got 0"),
    ("CSV path is a directory", "constrained-bench", ["--quick", "--out", "OUT"], "is a directory"),
    ("unknown study", "constrained-study", ["no_such_study"], "unknown study 'no_such_study'"),
    ("bad study CPUs", "constrained-study", ["tiny", "--num-cpus", "0"],
     "argument --num-cpus: must be an integer >= 1"),
])
def test_bad_input_exits_2_with_one_error_line(case, name, args, match, tmp_path):
    marker = tmp_path / "pwned"
    if case.startswith("YAML"):
        text = ("algo: sac\nenv_id: [constrained_envs/WallPolish-v0\n" if case == "YAML syntax"
                else f"algo: !!python/object/apply:os.system ['touch {marker}']\nenv_id: x\n")
        args = [str(_run_dir_with_config(tmp_path, text)) if a == "RUN" else a for a in args]
    if case == "CSV path is a directory":
        (tmp_path / "OUT" / "bench.csv").mkdir(parents=True)
        args = [str(tmp_path / "OUT") if a == "OUT" else a for a in args]
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    proc = _run(name, *args, cwd=cwd)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    (line,) = _error_lines(proc.stderr)
    assert line.startswith("error: ") and match in line, line
    assert not marker.exists()  # the YAML tag was not executed
    assert not list(cwd.iterdir())  # nothing written


def test_the_wrapper_makes_one_line_and_lets_other_errors_through(capsys):
    @exits_on_bad_input
    def main(argv=None):
        if argv == ["bad"]:
            raise ValueError("first line\n  second line")
        raise RuntimeError("a bug keeps its traceback")

    assert main(["bad"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == "error: first line second line\n"
    with pytest.raises(RuntimeError):
        main([])
