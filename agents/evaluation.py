"""Policy specs and the evaluation episode loop (one CSV row per episode, SPEC §5).

A *policy spec* is a string:

* a baseline name from :func:`baselines.controller_names` (``pd``,
  ``parra_vega_force``), optionally ``name@paper`` / ``name@stable`` for a
  labelled gain set of ``configs/baselines/<name>.yaml``. Baselines run
  through the env's per-physics-step hook (``prior=controller,
  residual_scale=0``), so they act at ``sim_hz`` as designed;
* a trained run directory (``runs/sac/WallPolish_0``: ``model.zip`` and
  ``config.yaml`` with ``algo``, ``env_id``, ``env_kwargs``, ``seed``), loaded
  with :func:`agents.run_dir.load_agent` and run with ``predict`` on
  :func:`agents.run_dir.make_eval_env` (observations normalised as in
  training), deterministically. An agent is evaluated on its own task only.

Episode ``e`` of seed ``s`` calls ``reset(seed=s·1000 + e)``. A baseline that
cannot serve a task (``ValueError`` when built or reset, e.g. a force
controller on a task without a surface) raises :class:`NotApplicable`;
:func:`run_job` turns it into a *skip* record, so a sweep never crashes on it.

Scenarios (:mod:`constrained_envs.scenarios`): a job runs one named scenario
(``scenario=`` of the env, for baselines through ``gym.make`` and for agents
as a :func:`agents.run_dir.make_eval_env` override, so an agent trained with
domain randomisation is evaluated on that one scenario). The scenario's values
are drawn from the episode's reset seed, so seeds differ under ranged
scenarios. :func:`expand_scenarios` turns scenario and suite names into
scenario names; a scenario that only perturbs the contact or the surface
(``contact``/``surface`` sections) has no effect on a task without a surface
and is not run there (:func:`scenario_skip_reason`; listed in ``skipped.csv``).
The row holds the scenario's name and its drawn values
(``scenario_values``: the flat ``episode_metrics["scenario_values"]`` dict as
compact JSON with sorted keys, see :mod:`agents.results`).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from agents.results import (
    EPISODES_CSV,
    KEY_COLUMNS,
    Key,
    ResultsWriter,
    remove_stale_temporaries,
    save_trace,
    trace_path,
    write_skipped,
)
from constrained_envs.metrics import METRIC_COLUMNS

BASELINE, AGENT = "baseline", "agent"
#: Scenario sections that act on the tool-surface contact or the surface only (no effect without a surface).
SURFACE_SECTIONS = ("contact", "surface")
#: Episodes per seed: ``reset(seed=seed · EPISODE_SEED_STRIDE + episode)``.
EPISODE_SEED_STRIDE = 1000
ENV_PREFIX, ENV_SUFFIX = "constrained_envs/", "-v0"
#: Thread-count variables set to 1 for worker processes (one process per core).
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


class NotApplicable(Exception):
    """The policy cannot serve this task (reported as skipped, not as a failure)."""


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec; ``label`` is the CSV ``policy`` value.

    Baselines: ``controller`` and ``gain_set`` (``None`` = the file's default).
    Agents: ``run_dir`` (absolute), ``algo`` and the training ``env_id``.
    """

    text: str
    label: str
    kind: str
    controller: str | None = None
    gain_set: str | None = None
    run_dir: str | None = None
    algo: str | None = None
    env_id: str | None = None

    @property
    def task(self) -> str | None:
        """The task an agent was trained on (``None`` for a baseline)."""
        return task_name(self.env_id) if self.env_id else None


@dataclass(frozen=True)
class Job:
    """One episode to evaluate; ``write_row=False`` re-runs a finished episode for its trace only."""

    spec: PolicySpec
    task: str
    seed: int
    episode: int
    scenario: str = "nominal"
    out_dir: str | None = None
    record_trace: bool = False
    write_row: bool = True

    @property
    def key(self) -> Key:
        return (self.spec.label, self.task, self.seed, self.episode, self.scenario)


# --- specs, tasks, scenarios -----------------------------------------------------------------
def task_names() -> tuple[str, ...]:
    from constrained_envs.tasks import TASK_NAMES

    return tuple(TASK_NAMES)


def env_id_of(task: str) -> str:
    return f"{ENV_PREFIX}{task}{ENV_SUFFIX}"


def task_name(env_id: str) -> str:
    """``constrained_envs/WallPolish-v0`` -> ``WallPolish`` (``ValueError`` if not one of ours)."""
    name = env_id.removeprefix(ENV_PREFIX).removesuffix(ENV_SUFFIX)
    if env_id != env_id_of(name) or name not in task_names():
        raise ValueError(f"unknown env id {env_id!r}; known: {[env_id_of(t) for t in task_names()]}")
    return name


def resolve_task(text: str) -> str:
    """A task name from ``WallPolish``, ``WallPolish-v0`` or ``constrained_envs/WallPolish-v0``."""
    name = text.removeprefix(ENV_PREFIX).removesuffix(ENV_SUFFIX)
    if name not in task_names():
        raise ValueError(f"unknown task {text!r}; known: {list(task_names())}")
    return name


def known_scenarios() -> str:
    """The known scenario and suite names, for error messages and ``--help``."""
    from constrained_envs.scenarios import scenario_names, suite_names

    return f"scenarios: {', '.join(scenario_names())}; suites: {', '.join(suite_names())}"


def check_scenario(scenario: str | None) -> str:
    """A scenario name of :func:`constrained_envs.scenarios.scenario_names` (``None`` = ``nominal``)."""
    from constrained_envs.scenarios import scenario_names, suite_members, suite_names

    scenario = "nominal" if scenario is None else str(scenario)
    if scenario in scenario_names():
        return scenario
    if scenario in suite_names():
        raise ValueError(f"{scenario!r} is a scenario suite (members {list(suite_members(scenario))}): "
                         "expand it with expand_scenarios")
    raise ValueError(f"unknown scenario {scenario!r}; known {known_scenarios()}")


def expand_scenarios(names: str | Sequence[str] | None) -> list[str]:
    """Scenario names from scenario and suite names (a suite gives its members), in order, without repeats.

    A name that is both a scenario and a suite (``nominal``, ``paper``) is the scenario. Unknown
    names are a ``ValueError`` listing the known scenarios and suites.
    """
    from constrained_envs.scenarios import scenario_names, suite_members, suite_names

    names = ["nominal"] if names is None else [names] if isinstance(names, str) else list(names)
    if not names:
        raise ValueError("no scenario given")
    out: list[str] = []
    unknown = []
    for name in names:
        if name in scenario_names():
            out.append(name)
        elif name in suite_names():
            out += suite_members(name)
        else:
            unknown.append(name)
    if unknown:
        raise ValueError(f"unknown scenario(s) {unknown}; known {known_scenarios()}")
    return list(dict.fromkeys(out))


@cache
def _task_has_surface(task: str) -> bool:
    from constrained_envs.tasks import make_task

    return make_task(task).surface is not None


def scenario_skip_reason(task: str, scenario: str) -> str | None:
    """Why ``scenario`` is not run on ``task`` (it only perturbs a surface the task lacks), or ``None``."""
    from constrained_envs.scenarios import load_scenario

    scn = load_scenario(scenario)
    sections = {k.split(".", 1)[0] for k in scn.params}
    if sections and sections <= set(SURFACE_SECTIONS) and not _task_has_surface(task):
        return (f"scenario {scenario!r} only perturbs the {'/'.join(sorted(sections))} and task {task!r} "
                "has no surface (no effect)")
    return None


def scenario_values_json(values: dict[str, Any]) -> str:
    """The flat drawn-values dict as compact JSON with sorted keys (the ``scenario_values`` column)."""
    return json.dumps(values, sort_keys=True, separators=(",", ":"),
                      default=lambda v: v.item() if isinstance(v, np.generic) else str(v))


def parse_policy(text: str) -> PolicySpec:
    """A :class:`PolicySpec` from a baseline name (``name[@gain_set]``) or a run directory.

    Raises ``ValueError`` naming the known baselines for an unknown name, and
    saying what is missing for a run directory that is not usable.
    """
    from baselines import controller_names
    from baselines.base import GAIN_SETS

    name, at, gain_set = text.partition("@")
    known = controller_names()
    if name in known:
        if at and gain_set not in GAIN_SETS:
            raise ValueError(f"unknown gain set {gain_set!r} in {text!r}; known: {list(GAIN_SETS)}")
        return PolicySpec(text=text, label=text, kind=BASELINE, controller=name, gain_set=gain_set or None)
    path = Path(text).expanduser()
    if os.sep in text or "/" in text or path.exists():
        return _parse_run_dir(text, path)
    raise ValueError(
        f"unknown policy {text!r}: not a baseline (known: {', '.join(known)}; "
        f"'name@paper' for a paper gain set) and not an existing run directory"
    )


def _parse_run_dir(text: str, path: Path) -> PolicySpec:
    import yaml

    if not path.is_dir():
        raise ValueError(f"run directory {text!r} does not exist")
    missing = [f for f in ("model.zip", "config.yaml") if not (path / f).is_file()]
    if missing:
        raise ValueError(f"run directory {text!r} lacks {missing} (not a finished training run?)")
    try:
        config = yaml.safe_load((path / "config.yaml").read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path / 'config.yaml'} is not valid YAML: {exc}") from None
    if not isinstance(config, dict) or not {"algo", "env_id"} <= set(config):
        raise ValueError(f"{path / 'config.yaml'} must hold at least 'algo' and 'env_id'")
    env_id = str(config["env_id"])
    try:
        task_name(env_id)
    except ValueError as exc:
        raise ValueError(f"run directory {text!r} was trained on an incompatible env: {exc}") from None
    full = path.resolve()
    return PolicySpec(text=text, label=f"{full.parent.name}/{full.name}", kind=AGENT,
                      run_dir=str(full), algo=str(config["algo"]), env_id=env_id)


def check_agent(spec: PolicySpec) -> None:
    """Load an agent once and check its observation space against its eval env (``ValueError``)."""
    try:
        loaded = _load_agent(spec.run_dir)
        env = _make_agent_env(loaded, record_trace=False)
    except NotApplicable as exc:
        raise ValueError(str(exc)) from None
    except Exception as exc:  # a corrupt zip, a missing package, a config the env rejects
        raise ValueError(f"cannot load run directory {spec.text!r}: {type(exc).__name__}: {exc}") from None
    try:
        want = getattr(loaded.policy, "observation_space", None)
        have = env.observation_space
        if want is not None and tuple(want.shape) != tuple(have.shape):
            raise ValueError(f"run directory {spec.text!r}: the policy expects observations of shape "
                             f"{tuple(want.shape)}, its eval env gives {tuple(have.shape)}")
    finally:
        env.close()


def plan_jobs(
    specs: list[PolicySpec], tasks: list[str], seeds: list[int], episodes: int,
    scenario: str | Sequence[str] = "nominal", out_dir: str | Path | None = None, record_trace: bool = False,
) -> tuple[list[Job], list[dict[str, str]]]:
    """Every (policy, task, seed, episode, scenario) job, and the pairs not evaluated.

    ``scenario`` is one name or several (scenario or suite names, see
    :func:`expand_scenarios`). Agents only run on the task they were trained
    on; an agent whose task is not among ``tasks`` is a ``ValueError``. A
    scenario without effect on a task (:func:`scenario_skip_reason`) is not
    run there: it is a ``not_run`` record with its ``scenario``.
    """
    scenarios = expand_scenarios(scenario)
    if episodes < 1 or episodes > EPISODE_SEED_STRIDE:
        raise ValueError(f"episodes must be in 1..{EPISODE_SEED_STRIDE}, got {episodes}")
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be >= 0, got {seeds}")
    labels = [s.label for s in specs]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise ValueError(f"policies given twice (or two run dirs with the same label): {dupes}")
    jobs, not_run = [], []
    for spec in specs:
        if spec.kind == AGENT and spec.task not in tasks:
            raise ValueError(f"agent {spec.text!r} was trained on {spec.task}, which is not among the tasks {tasks}")
        for task in tasks:
            if spec.kind == AGENT and task != spec.task:
                not_run.append({"policy": spec.label, "task": task, "reason": f"agent trained on {spec.task}"})
                continue
            for scn in scenarios:
                reason = scenario_skip_reason(task, scn)
                if reason is not None:
                    not_run.append({"policy": spec.label, "task": task, "scenario": scn, "reason": reason})
                    continue
                for seed in seeds:
                    for e in range(episodes):
                        jobs.append(Job(spec, task, int(seed), e, scn,
                                        None if out_dir is None else str(out_dir), record_trace))
    return jobs, not_run


# --- one episode -----------------------------------------------------------------------------
def episode_seed(seed: int, episode: int) -> int:
    return seed * EPISODE_SEED_STRIDE + episode


def evaluate_episode(
    spec: str | PolicySpec, env_id: str, seed: int, episode: int,
    scenario: str | None = None, record_trace: bool = False,
) -> dict[str, Any]:
    """Run one episode; the row is identifiers + ``scenario_values`` + ``episode_metrics`` + ``wall_clock_s``.

    With ``record_trace`` the dict also holds ``"trace"`` (not a CSV column):
    the env's physics-rate trace plus ``x``, ``x_d``, ``q_d``, ``task_err``
    (``|x − x_d|``, m) and ``f_d`` (N). Raises :class:`NotApplicable` if the
    policy cannot serve the task.
    """
    spec = spec if isinstance(spec, PolicySpec) else parse_policy(spec)
    scenario = check_scenario(scenario)
    task = task_name(env_id)
    if spec.kind == BASELINE:
        info, task_obj, wall = _run_baseline(spec, env_id, episode_seed(seed, episode), record_trace, scenario)
    else:
        if env_id != spec.env_id:
            raise NotApplicable(f"agent trained on {spec.env_id}, not {env_id}")
        info, task_obj, wall = _run_agent(spec, episode_seed(seed, episode), record_trace, scenario)
    metrics = info.get("episode_metrics")
    if metrics is None:
        raise RuntimeError(f"{spec.label} on {task}: the episode ended without episode_metrics "
                           "(a TimeLimit shorter than the task duration?)")
    row: dict[str, Any] = {"policy": spec.label, "policy_kind": spec.kind, "task": task, "env_id": env_id,
                           "seed": int(seed), "episode": int(episode), "scenario": scenario,
                           "scenario_values": scenario_values_json(metrics.get("scenario_values") or {})}
    if metrics.get("scenario", scenario) != scenario:
        raise RuntimeError(f"{spec.label} on {task}: the env ran scenario {metrics['scenario']!r}, "
                           f"not {scenario!r}")
    row.update({c: metrics[c] for c in METRIC_COLUMNS})
    row.update({"steps": metrics["steps"], "return": metrics["return"],
                "termination": metrics["termination"], "wall_clock_s": wall})
    if record_trace:
        row["trace"] = derived_trace(task_obj, info["trace"])
    return row


def derived_trace(task: Any, trace: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The env trace plus reference and errors for plots: ``x, x_d, q_d, task_err, f_d``."""
    from constrained_envs.model.kinematics import forward_kinematics_batch

    q = trace["q"]
    ref = task.reference_table(trace["t"])
    x, _, _ = forward_kinematics_batch(task.arm, q, np.zeros_like(q), np.zeros_like(q))
    out = {k: np.asarray(v) for k, v in trace.items()}
    out.update({"x": x, "x_d": ref.x, "q_d": ref.q, "task_err": np.linalg.norm(x - ref.x, axis=1),
                "f_d": np.asarray(ref.f_d, dtype=float)})
    return out


def _run_baseline(spec: PolicySpec, env_id: str, reset_seed: int, record_trace: bool,
                  scenario: str = "nominal"):
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from baselines import make_controller

    task = task_name(env_id)
    try:
        controller = make_controller(spec.controller, task=task, gain_set=spec.gain_set)
    except ValueError as exc:
        raise NotApplicable(f"cannot build {spec.label} for {task}: {exc}") from None
    try:  # the env resets the prior once at construction: a task it cannot serve fails here
        env = gym.make(env_id, prior=controller, residual_scale=0.0, record_trace=record_trace,
                       scenario=scenario, disable_env_checker=True)
    except ValueError as exc:  # e.g. a force controller on a task without a surface
        raise NotApplicable(str(exc)) from None
    try:
        t0 = time.perf_counter()
        env.reset(seed=reset_seed)
        zero = np.zeros(2)
        while True:
            *_, terminated, truncated, info = env.step(zero)
            if terminated or truncated:
                break
        return info, env.unwrapped.task, time.perf_counter() - t0
    finally:
        env.close()


_AGENTS: dict[str, Any] = {}


def _load_agent(run_dir: str) -> Any:
    """``agents.run_dir.load_agent`` cached per process (one load per worker)."""
    if run_dir not in _AGENTS:
        try:
            from agents.run_dir import load_agent
        except ImportError as exc:
            raise NotApplicable(f"agents.run_dir is not available, cannot evaluate trained runs: {exc}") from None
        _AGENTS[run_dir] = load_agent(run_dir)
    return _AGENTS[run_dir]


def _make_agent_env(loaded: Any, record_trace: bool, scenario: str = "nominal") -> Any:
    """The agent's eval env on ``scenario`` (replacing a training scenario or scenario list)."""
    from agents.run_dir import make_eval_env

    extra = {"record_trace": True} if record_trace else {}
    return make_eval_env(loaded, scenario=scenario, **extra)


def _run_agent(spec: PolicySpec, reset_seed: int, record_trace: bool, scenario: str = "nominal"):
    loaded = _load_agent(spec.run_dir)
    env = _make_agent_env(loaded, record_trace, scenario)
    policy = loaded.policy
    vec = _is_vec_env(env)
    try:
        t0 = time.perf_counter()
        state, start = None, np.ones(1, dtype=bool)
        if vec:  # an SB3 VecEnv (e.g. VecNormalize) of one env
            env.seed(reset_seed)
            obs = env.reset()
            while True:
                action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
                obs, _, dones, infos = env.step(action)
                start = dones
                if dones[0]:
                    info = infos[0]
                    break
            task = env.get_attr("task")[0]
        else:
            obs, _ = env.reset(seed=reset_seed)
            while True:
                action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
                obs, _, terminated, truncated, info = env.step(action)
                start = np.zeros(1, dtype=bool)
                if terminated or truncated:
                    break
            task = env.unwrapped.task
        return info, task, time.perf_counter() - t0
    finally:
        env.close()


def _is_vec_env(env: Any) -> bool:
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        return False
    return isinstance(env, VecEnv)


# --- jobs (also the multiprocessing worker entry point) ----------------------------------------
def run_job(job: Job) -> dict[str, Any]:
    """Evaluate one job; never raises. Returns ``{"key", "row"}``, ``{"key", "skip"}`` or ``{"key", "error"}``.

    A recorded trace is saved by the worker itself (atomically) before the
    row is returned, so every row in the CSV has its trace when asked for.
    """
    out: dict[str, Any] = {"key": job.key, "write_row": job.write_row}
    try:
        row = evaluate_episode(job.spec, env_id_of(job.task), job.seed, job.episode, job.scenario,
                               record_trace=job.record_trace)
    except NotApplicable as exc:
        out["skip"] = str(exc)
        return out
    except Exception as exc:  # reported by the parent; the sweep goes on
        out["error"] = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=6)}"
        return out
    trace = row.pop("trace", None)
    if trace is not None and job.out_dir is not None:
        save_trace(trace_path(job.out_dir, job.key), trace, job.key)
    out["row"] = row
    return out


def init_worker() -> None:
    """Pool initializer: one torch thread per worker (SPEC §7); Ctrl-C is handled by the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def trace_only(job: Job) -> Job:
    """The job re-run to record the trace of an episode whose row exists."""
    return replace(job, record_trace=True, write_row=False)


@dataclass
class RunReport:
    """What :func:`run_jobs` did: rows written, rows found done, skipped pairs, failed jobs."""

    written: int = 0
    already_done: int = 0
    skipped: list[dict[str, str]] = field(default_factory=list)
    errors: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0


def run_jobs(jobs: list[Job], out_dir: str | Path, workers: int = 1, progress: bool = True,
             not_run: list[dict[str, str]] | tuple = ()) -> RunReport:
    """Evaluate ``jobs`` into ``<out_dir>/episodes.csv``, resuming: finished keys are not re-run.

    Skipped (policy, task) pairs hold ``scenario = ""`` (every scenario).
    ``workers > 1`` uses a spawn-context process pool; this process writes
    each row as it arrives, so an interrupted run keeps every finished row.
    Jobs whose row exists but whose requested trace is missing are re-run for
    the trace only. Skipped pairs (and ``not_run``) are merged into
    ``skipped.csv``. Failures do not stop the sweep: they are in the report.
    """
    out = Path(out_dir)
    report = RunReport()
    t0 = time.perf_counter()
    remove_stale_temporaries(out)
    skips: dict[tuple[str, str], dict[str, str]] = {}
    with ResultsWriter(out / EPISODES_CSV) as writer:
        pending = [j for j in jobs if j.key not in writer.done]
        report.already_done = len(jobs) - len(pending)
        pending += [trace_only(j) for j in jobs if j.key in writer.done and j.record_trace
                    and not trace_path(out, j.key).exists()]
        with _results(pending, workers) as results, _progress(len(pending), progress) as bar:
            for res in results:
                policy, task, seed, episode, scenario = res["key"]
                if "row" in res:
                    if res["write_row"] and writer.write(res["row"]):
                        report.written += 1
                elif "skip" in res:
                    skips[(policy, task)] = {"policy": policy, "task": task, "scenario": "",
                                             "reason": res["skip"]}
                else:
                    report.errors.append({"policy": policy, "task": task, "seed": seed, "episode": episode,
                                          "scenario": scenario, "error": res["error"]})
                bar.set_postfix_str(f"{policy} {task}", refresh=False)
                bar.update(1)
    report.skipped = list(skips.values())
    if report.skipped or not_run:
        write_skipped(out, report.skipped + list(not_run))
    report.seconds = time.perf_counter() - t0
    return report


@contextmanager
def _results(jobs: list[Job], workers: int) -> Iterator[Iterator[dict[str, Any]]]:
    if workers <= 1 or len(jobs) <= 1:
        yield map(run_job, jobs)
        return
    ctx = multiprocessing.get_context("spawn")
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    os.environ.update({k: "1" for k in THREAD_VARIABLES})  # inherited by the children at spawn
    try:
        pool = ctx.Pool(processes=min(workers, len(jobs)), initializer=init_worker)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    with pool:
        yield pool.imap_unordered(run_job, jobs, chunksize=1)


@contextmanager
def _progress(total: int, enabled: bool) -> Iterator[Any]:
    from tqdm import tqdm

    bar = tqdm(total=total, desc="episodes", unit="ep", disable=not enabled or total == 0, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()


__all__ = [
    "AGENT", "BASELINE", "KEY_COLUMNS", "SURFACE_SECTIONS", "Job", "NotApplicable", "PolicySpec", "RunReport",
    "check_agent", "check_scenario", "derived_trace", "env_id_of", "episode_seed", "evaluate_episode",
    "expand_scenarios", "init_worker", "known_scenarios", "parse_policy", "plan_jobs", "resolve_task", "run_job",
    "run_jobs", "scenario_skip_reason", "scenario_values_json", "task_name", "trace_only",
]
