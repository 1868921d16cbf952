"""Evaluation: ControllerPolicy vs the env hook, the evaluate CLI end to end, resume, workers, bad input,
the results writer and statistics, an untrained residual agent. constrained-compare is in
test_evaluation_compare.py."""

from __future__ import annotations

import importlib.util
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.cli import evaluate  # noqa: E402
from agents.evaluation import run_jobs  # noqa: E402
from agents.results import CSV_COLUMNS, ResultsWriter, read_episodes  # noqa: E402
from agents.specs import parse_policy, plan_jobs  # noqa: E402
from agents.summary import mean_ci  # noqa: E402
from baselines.policy import ControllerPolicy  # noqa: E402
from constrained_envs.env import ConstrainedArmEnv  # noqa: E402

EVALUATE = [sys.executable, "-m", "agents.cli.evaluate"]
E2E_ARGS = ["--policies", "pd", "computed_torque", "--tasks", "PayloadTracking", "FreeMotion",
            "--seeds", "0", "--episodes", "1", "--no-progress"]
#: Columns that differ between two runs of the same episode.
VOLATILE = ("wall_clock_s",)


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"_script_{name}", ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _sorted(df):
    return df.sort_values(["policy", "task", "seed", "episode"]).reset_index(drop=True)


def _stable(df):
    return _sorted(df).drop(columns=list(VOLATILE))


# --- ControllerPolicy ------------------------------------------------------------------------------
def _rollout(env, act):
    obs, _ = env.reset(seed=0)
    start = True
    while True:
        action, _ = act(obs, start)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info


@pytest.mark.parametrize("controller, task, duration", [("pd", "FreeMotion", 1.0),
                                                        ("computed_torque", "PayloadTracking", 2.0)])
def test_controller_policy_matches_the_env_hook(controller, task, duration):
    kw = dict(control_hz=1000, record_trace=True, duration=duration)
    hook = ConstrainedArmEnv(task, prior=controller, residual_scale=0.0, **kw)
    plain = ConstrainedArmEnv(task, **kw)
    policy = ControllerPolicy(controller, plain)
    a = _rollout(hook, lambda obs, start: (np.zeros(2), None))
    b = _rollout(plain, lambda obs, start: policy.predict(obs, episode_start=start))
    hook.close()
    plain.close()
    ta, tb = a["trace"], b["trace"]
    assert len(ta["t"]) == len(tb["t"]) == int(duration * 1000) + 1
    for k in ("q", "dq", "tau"):
        np.testing.assert_allclose(tb[k], ta[k], rtol=0, atol=1e-9, err_msg=k)
    assert a["episode_metrics"]["termination"] == b["episode_metrics"]["termination"] == "time_limit"


def test_controller_policy_batched_observation_and_reset_on_new_episode():
    env = ConstrainedArmEnv("FreeMotion", duration=0.05)
    policy = ControllerPolicy("pd", env)
    obs, _ = env.reset(seed=0)
    first, _ = policy.predict(obs[None, :], episode_start=np.array([True]))
    assert first.shape == (1, 2) and first.dtype == np.float64 and np.all(np.abs(first) <= 1)
    for _ in range(3):
        env.step(policy.predict(obs)[0])
    obs, _ = env.reset(seed=1)  # a new episode without episode_start: the env clock went back
    again, _ = policy.predict(obs[None, :])
    np.testing.assert_array_equal(again, first)
    env.close()
    with pytest.raises(ValueError, match="without a prior"):
        ControllerPolicy("pd", ConstrainedArmEnv("FreeMotion", prior="pd", duration=0.05))


# --- constrained-evaluate end to end ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def e2e(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval") / "out"
    proc = subprocess.run([*EVALUATE, *E2E_ARGS, "--out", str(out), "--traces"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return out, read_episodes(out / "episodes.csv")


def test_evaluate_writes_documented_columns_and_plausible_values(e2e):
    out, df = e2e
    assert tuple(df.columns) == CSV_COLUMNS
    assert len(df) == 4 and not df.duplicated(["policy", "task", "seed", "episode", "scenario"]).any()
    assert set(df["policy_kind"]) == {"baseline"} and set(df["scenario"]) == {"nominal"}
    assert set(df["termination"]) == {"time_limit"}
    assert (df["wall_clock_s"] > 0).all()
    for task, seconds in (("PayloadTracking", 2.0), ("FreeMotion", 10.0)):
        rows = df[df["task"] == task]
        assert (rows["physics_steps"] == seconds * 1000 + 1).all() and (rows["steps"] == seconds * 100).all()
        assert rows["force_err_rms"].isna().all()  # no force desired in free motion
        pd_row, ct = (rows[rows["policy"] == p].iloc[0] for p in ("pd", "computed_torque"))
        assert pd_row["task_err_rms_post"] > 3 * ct["task_err_rms_post"]
        assert pd_row["return"] < ct["return"]
    ct = df[(df["policy"] == "computed_torque") & (df["task"] == "PayloadTracking")].iloc[0]
    # post-transient = the hold phase from t = 1 s, which starts at the end of the move (2.2 cm)
    assert ct["task_err_rms_post"] < 0.01 and ct["task_err_final"] < 1e-3 and ct["task_err_max_post"] < 0.03


def test_evaluate_writes_summary_plots_and_traces(e2e):
    out, _ = e2e
    summary = (out / "summary.md").read_text()
    for name in ("`pd`", "`computed_torque`", "## PayloadTracking", "## FreeMotion", "time_limit"):
        assert name in summary
    for png in ("timeseries_PayloadTracking.png", "timeseries_FreeMotion.png", "bars_task_err_rms_post.png",
                "bars_return.png"):
        assert (out / png).stat().st_size > 1000, png
    traces = sorted((out / "traces").glob("*.npz"))
    assert len(traces) == 4 and not list((out / "traces").glob(".*.tmp"))
    with np.load(traces[0]) as z:
        assert {"t", "q", "tau", "f_n", "f_d", "task_err"} <= set(z.files)


def test_resume_after_a_truncated_last_line_adds_no_duplicate_and_loses_no_row(e2e, tmp_path):
    out, df = e2e
    lines = (out / "episodes.csv").read_text().splitlines(keepends=True)
    (tmp_path / "episodes.csv").write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    assert evaluate.main([*E2E_ARGS, "--out", str(tmp_path), "--no-plots"]) == 0
    text = (tmp_path / "episodes.csv").read_text()
    assert text.endswith("\n") and text.count("\n") == 5
    resumed = read_episodes(tmp_path / "episodes.csv")
    assert len(resumed) == 4 and not resumed.duplicated(["policy", "task", "seed", "episode"]).any()
    assert _stable(resumed).equals(_stable(df))
    # a second run finds everything done
    assert evaluate.main([*E2E_ARGS, "--out", str(tmp_path), "--no-plots"]) == 0
    assert (tmp_path / "episodes.csv").read_text() == text


def test_workers_2_give_the_same_rows_as_workers_1(e2e, tmp_path):
    _, df = e2e
    assert evaluate.main([*E2E_ARGS, "--out", str(tmp_path), "--workers", "2", "--no-plots"]) == 0
    assert _stable(read_episodes(tmp_path / "episodes.csv")).equals(_stable(df))


def test_killed_run_resumes_without_duplicates(tmp_path):
    args = [*EVALUATE, "--policies", "pd", "--tasks", "PayloadTracking", "--seeds",
            *map(str, range(20)), "--out", str(tmp_path), "--no-progress", "--no-plots"]
    csv = tmp_path / "episodes.csv"
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None:
        if _stored_rows(tmp_path) >= 2:
            break
        time.sleep(0.02)
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    killed = proc.wait(timeout=30) == -signal.SIGKILL
    before = _stored_rows(tmp_path)
    assert before >= 2 and (before < 20) == killed
    assert subprocess.run(args, cwd=ROOT, capture_output=True, timeout=120).returncode == 0
    df = read_episodes(csv)
    assert sorted(df["seed"]) == list(range(20))


def _stored_rows(out) -> int:
    """Rows committed to ``<out>/results.sqlite`` so far (0 before the table exists)."""
    import sqlite3

    path = out / "results.sqlite"
    if not path.exists():
        return 0
    con = sqlite3.connect(f"{path.as_uri()}?mode=ro", uri=True, timeout=10)
    try:
        return con.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    except sqlite3.OperationalError:  # the table is being created
        return 0
    finally:
        con.close()


# --- bad input ---------------------------------------------------------------------------------------
def _incomplete_run_dir(tmp_path):
    d = tmp_path / "runs" / "sac" / "WallPolish_0"
    d.mkdir(parents=True)
    (d / "config.yaml").write_text("algo: sac\nenv_id: constrained_envs/WallPolish-v0\n")
    return str(d)


@pytest.mark.parametrize("case, match", [
    ("unknown_policy", "known: .*computed_torque.*pd"),
    ("unknown_task", "unknown task 'Nope'"),
    ("missing_run_dir", "does not exist"),
    ("incomplete_run_dir", "lacks \\['model.zip'\\]"),
    ("bad_scenario", "unknown scenario"),
    ("bad_gain_set", "unknown gain set"),
    ("foreign_csv", "other columns"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(case, match, tmp_path, capsys):
    policies, tasks, extra = ["pd"], ["PayloadTracking"], []
    if case == "unknown_policy":
        policies = ["pd", "no_such_controller"]
    elif case == "unknown_task":
        tasks = ["Nope"]
    elif case == "missing_run_dir":
        policies = [str(tmp_path / "runs" / "sac" / "Missing_0")]
    elif case == "incomplete_run_dir":
        policies, tasks = [_incomplete_run_dir(tmp_path)], ["WallPolish"]
    elif case == "bad_scenario":
        extra = ["--scenario", "windy"]
    elif case == "bad_gain_set":
        policies = ["pd@best"]
    out = tmp_path / "out"
    if case == "foreign_csv":  # an older results table: refused, left untouched
        out.mkdir()
        (out / "episodes.csv").write_text("policy,task,score\npd,FreeMotion,1\n")
    assert evaluate.main(["--policies", *policies, "--tasks", *tasks, "--out", str(out), *extra]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: ") and re.search(match, line)
    if case == "foreign_csv":
        assert sorted(p.name for p in out.iterdir()) == ["episodes.csv"]
        assert (out / "episodes.csv").read_text().startswith("policy,task,score\n")
    else:
        assert not out.exists()


def test_a_baseline_that_cannot_serve_a_task_is_skipped(tmp_path):
    specs = [parse_policy("parra_vega_force")]
    jobs, _ = plan_jobs(specs, ["PayloadTracking"], [0], 1, "nominal", out_dir=tmp_path)
    report = run_jobs(jobs, tmp_path, progress=False)
    assert report.written == 0 and not report.errors
    assert [(s["policy"], s["task"]) for s in report.skipped] == [("parra_vega_force", "PayloadTracking")]
    from agents.summary import write_summary

    summary = write_summary(tmp_path).read_text()
    assert "## Skipped" in summary and "constraint surface" in summary


# --- results and statistics ------------------------------------------------------------------------------
def test_results_writer_ignores_a_truncated_tail_and_refuses_duplicates(tmp_path):
    path = tmp_path / "episodes.csv"
    row = {c: 0.0 for c in CSV_COLUMNS}
    row.update(policy="pd", policy_kind="baseline", task="FreeMotion", env_id="x", seed=0, episode=0,
               scenario="nominal", termination="time_limit", first_collision_time=None)
    with ResultsWriter(path) as w:
        assert w.write(row) and not w.write(row)
    (tmp_path / "results.sqlite").unlink()  # a folder from before the store: its CSV is imported
    with open(path, "a") as f:
        f.write("pd,baseline,FreeMo")  # a write killed mid-line
    with ResultsWriter(path) as w:
        assert w.imported == 1 and w.done == {("pd", "FreeMotion", 0, 0, "nominal")}
        assert w.write({**row, "episode": 1})
    assert path.read_text().count("\n") == 3
    df = read_episodes(path)
    assert list(df["episode"]) == [0, 1] and df["first_collision_time"].isna().all()


def test_confidence_interval_uses_student_t():
    mean, ci, n = mean_ci([1.0, 2.0, 3.0, float("nan")])
    assert (mean, n) == (2.0, 3) and ci == pytest.approx(4.3027 * 1.0 / np.sqrt(3), rel=1e-4)  # t_{0.975, 2}
    assert mean_ci([5.0])[1] is None and mean_ci([])[2] == 0
    assert mean_ci([0.7, 0.7, 0.7]) == (pytest.approx(0.7), None, 3)  # identical episodes: no CI


# --- trained runs -----------------------------------------------------------------------------------------
def test_untrained_residual_agent_equals_its_prior(tmp_path):
    """A residual agent starts exactly at its prior (zeroed mean layer): same episode, via predict."""
    pytest.importorskip("stable_baselines3")
    run_dir = tmp_path / "runs" / "residual_sac" / "PayloadTracking_0"
    train = _script("train")
    rc = train.main(["--algo", "residual_sac", "--env", "constrained_envs/PayloadTracking-v0", "--timesteps", "64",
                     "--run-dir", str(run_dir), "--no-progress-bar", "--set", "learning_starts=1000",
                     "--set", "buffer_size=1000", "--eval-freq", "100000", "--checkpoint-freq", "100000"])
    assert rc == 0 and (run_dir / "model.zip").is_file()
    from agents.run_dir import load_config

    prior = load_config(run_dir).env_kwargs["prior"]
    out = tmp_path / "out"
    rc = evaluate.main(["--policies", str(run_dir), prior, "--tasks", "PayloadTracking",
                                   "--out", str(out), "--no-progress", "--no-plots"])
    assert rc == 0
    df = _sorted(read_episodes(out / "episodes.csv")).set_index("policy")
    agent, base = df.loc["residual_sac/PayloadTracking_0"], df.loc[prior]
    assert agent["policy_kind"] == "agent" and base["policy_kind"] == "baseline"
    for col in ("task_err_rms", "task_err_max_post", "torque_rms", "return"):
        assert agent[col] == pytest.approx(base[col], rel=1e-9, abs=1e-12), col
