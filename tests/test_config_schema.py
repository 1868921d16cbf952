"""One validated schema for every configuration (issue 9): the issue's reproducers, no defaults in
code, the shared value types and their messages, the YAML reader."""

from __future__ import annotations

import math
import re
from pathlib import Path

import gymnasium as gym
import pytest
from pydantic import BaseModel

import constrained_envs  # noqa: F401  (registers the IDs)
from agents.run_config import HarnessKeys, RunConfig
from baselines import controller_class, controller_names, load_gains, make_controller
from constrained_envs import PANDA_TASK_NAMES, config_files
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.env_options import MAX_PHYSICS_STEPS, check_env_kwargs
from constrained_envs.scenarios import FIELDS, ScenarioBody, load_scenario
from constrained_envs.schema import Bool, StrictModel, choice, integer, pair, ranged, real, validate, vector
from constrained_envs.tasks import TASKS, ClippedReward, DenseReward, make_task
from constrained_envs.tasks import config as task_base

REPO = Path(__file__).resolve().parents[1]


def _make(task: str, **kwargs):
    env = gym.make(f"constrained_envs/{task}-v0", **kwargs)
    env.close()


# --- the issue's reproducers ----------------------------------------------------------------------
@pytest.mark.parametrize(("task", "kwargs", "message"), [
    ("FreeMotion", {"arm": [1, 2]}, "FreeMotion.arm must be a mapping of ['l1', 'l2'"),
    ("CircleConstraint", {"reward": "abc"}, "CircleConstraint.reward must be one of 'dense', 'clipped', got 'abc'"),
    ("CircleConstraint", {"dense_reward": "abc"}, "CircleConstraint.dense_reward must be a mapping of ['position'"),
    ("CircleConstraint", {"arm": {"l2": 1e300}}, "CircleConstraint.arm.l2 must be a finite number in [0.05, 10] m, "
                                                  "got 1e+300"),
    ("FineMotion", {"duration": 1e9, "path_speed": 0}, "FineMotion.duration must be a finite number in (0, 3600] s"),
    ("FineMotion", {"path_start_z": "1.0"}, "FineMotion.path_start_z must be a finite number in [-10, 10] m, "
                                            "got '1.0'"),
    ("WallPolish", {"torque_limit": ["a", "b"]}, "WallPolish.torque_limit must be a list of 2 finite numbers"),
    # accepted silently before
    ("WallPolish", {"duration": True}, "WallPolish.duration must be a finite number in (0, 3600] s, got True"),
    ("FineMotion", {"terminate_on_collision": [1, 2, 3]}, "FineMotion.terminate_on_collision must be true or false"),
    ("WallPolish", {"contact": {"friction": False}}, "WallPolish.contact.friction must be a finite number in [0, 10]"),
    ("WallPolish", {"path_speed": math.nan}, "WallPolish.path_speed must be a finite number in [-10, 10] m/s, got nan"),
    ("CircleConstraint", {"frequency": math.inf}, "CircleConstraint.frequency must be a finite number"),
    ("FreeMotion", {"phase": [0.0, math.nan]}, "FreeMotion.phase must be a list of 2 finite numbers"),
    ("FreeMotion", {"amplitude": [1.0, math.inf]}, "FreeMotion.amplitude must be a list of 2 finite numbers"),
    ("CircleConstraint", {"desired_force": 1e300}, "CircleConstraint.desired_force must be a finite number"),
    ("PayloadTracking", {"q_start_deg": [1e300, 1.0]}, "PayloadTracking.q_start_deg must be a list of 2"),
    # the env's own arguments
    ("WallPolish", {"render_mode": True}, "ConstrainedArmEnv.render_mode must be one of"),
    ("WallPolish", {"record_trace": "yes"}, "ConstrainedArmEnv.record_trace must be true or false"),
    ("WallPolish", {"sim_hz": 1e9}, "ConstrainedArmEnv.sim_hz must be an integer in [100, 100000] Hz"),
    ("WallPolish", {"control_hz": True}, "ConstrainedArmEnv.control_hz must be an integer"),
    ("WallPolish", {"prior": "pd", "residual_scale": "0.2"}, "ConstrainedArmEnv.residual_scale must be a finite"),
    ("WallPolish", {"prior": 3}, "ConstrainedArmEnv.prior must be a controller name or a Controller"),
    ("FreeMotion", {"prior": "parra_vega_force"}, "ConstrainedArmEnv.prior: controller 'parra_vega_force' needs"),
    ("FineMotion", {"duration": 900.0, "path_speed": 0.0, "sim_hz": 10_000},
     f"exceeds the limit of {MAX_PHYSICS_STEPS}"),
    ("WallPolish", {"duration": 0.001}, "shorter than one control period"),
])
def test_issue_reproducers_are_value_errors_naming_the_field(task, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _make(task, **kwargs)


def test_a_reference_out_of_reach_names_the_fields_that_set_it():
    with pytest.raises(ValueError, match=r"WallPolish: the reference leaves the workspace .*; it is set by "
                                         r"wall_x = 1\.2, path_start_z = -0\.35, path_speed = 0\.25, "
                                         r"duration = 8\.0, elbow = 1, arm\.l1 = 1\.0, arm\.l2 = 0\.8"):
        make_task("WallPolish", duration=8.0)  # z_d reaches 1.65 m: out of the arm's 1.8 m reach at x = 1.2
    with pytest.raises(ValueError, match=r"start state is out of reach .* start_offset_z = -2\.0"):
        make_task("FineMotion", start_offset_z=-2.0)
    with pytest.raises(ValueError, match=r"PayloadTracking: the reference leaves the workspace .*line_goal"):
        make_task("PayloadTracking", reference="line", line_goal=(3.0, 3.0))


def test_cross_field_checks_name_their_fields():
    with pytest.raises(ValueError, match=r"WallPolish: force_mean - \|force_amplitude\| must be > 0 N"):
        make_task("WallPolish", force_amplitude=25.0)
    with pytest.raises(ValueError, match=r"PayloadTracking: move_time must be <= duration"):
        make_task("PayloadTracking", move_time=3.0)
    with pytest.raises(ValueError, match=r"WallPolish.contact: damping needs a stiffness"):
        make_task("WallPolish", contact={"damping": 10.0})
    with pytest.raises(ValueError, match=r"WallPolish.arm: lc2 and I2 are both 0"):
        make_task("WallPolish", arm={"lc2": 0.0, "I2": 0.0})


def test_the_env_signature_defaults_are_env_options_defaults():
    import inspect

    from constrained_envs.env import ConstrainedArmEnv
    from constrained_envs.env_options import ENV_DEFAULTS

    params = inspect.signature(ConstrainedArmEnv).parameters
    assert {k: params[k].default for k in ENV_DEFAULTS} == ENV_DEFAULTS
    assert set(params) == {"task", "task_overrides", *ENV_DEFAULTS}


def test_env_kwargs_are_checked_without_building_the_env():
    check_env_kwargs("WallPolish", {"duration": 4.0, "prior": "pd", "scenario": "stress"})
    with pytest.raises(ValueError, match=r"WallPolish.duration"):
        check_env_kwargs("WallPolish", {"duration": -1.0})
    with pytest.raises(ValueError, match=r"ConstrainedArmEnv.prior: unknown controller 'nope'"):
        check_env_kwargs("WallPolish", {"prior": "nope"})


# --- no defaults in code: the YAML files set every value ------------------------------------------
def _required_everywhere(model: type[BaseModel]) -> list[str]:
    return [name for name, f in model.model_fields.items() if not f.is_required()]


@pytest.mark.parametrize("task", sorted(TASKS))
def test_task_fields_have_no_code_defaults(task):
    config = TASKS[task].Config
    assert _required_everywhere(config) == []
    for nested in (task_base.ArmConfig, task_base.ContactConfig, DenseReward, ClippedReward):
        assert _required_everywhere(nested) == []
    # model_error is sparse by design: a parameter it does not name has no error
    assert set(task_base.ModelErrorConfig.model_fields) == {"m1", "m2", "lc1", "lc2", "I1", "I2", "b1", "b2"}


@pytest.mark.parametrize("name", controller_names())
def test_gains_have_no_code_defaults(name):
    assert _required_everywhere(controller_class(name).Gains) == []


def test_run_config_has_no_code_defaults():
    assert _required_everywhere(RunConfig) == []
    assert set(HarnessKeys.model_fields) == {"n_timesteps", "n_envs", "env_kwargs", "normalize", "eval_scenario"}


def test_a_task_file_lacking_a_field_is_an_error_naming_it(tmp_path, monkeypatch):
    text = (REPO / "configs" / "tasks" / "WallPolish.yaml").read_text()
    (tmp_path / "WallPolish.yaml").write_text(re.sub(r"^duration:.*\n", "", text, flags=re.M))
    monkeypatch.setattr(task_base, "packaged_path", lambda folder, name: tmp_path / f"{name}.yaml")
    task_base._packaged_values.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"WallPolish \(configs/tasks/WallPolish.yaml\): duration is missing"):
            make_task("WallPolish")
        (tmp_path / "WallPolish.yaml").write_text(text + "arm: {l1: 1.0}\n")
        with pytest.raises(ValueError, match=r"configs/tasks/WallPolish.yaml is not valid YAML: line \d+.*duplicate"):
            make_task("WallPolish")
        (tmp_path / "WallPolish.yaml").unlink()
        with pytest.raises(ValueError, match=r"config file configs/tasks/WallPolish.yaml not found"):
            make_task("WallPolish")
    finally:
        task_base._packaged_values.cache_clear()


def test_gain_files_missing_or_without_entry_are_errors(tmp_path, monkeypatch):
    import baselines.base as base

    with pytest.raises(ValueError, match="unknown controller"):
        load_gains("no_such_controller", "WallPolish")
    (tmp_path / "pd.yaml").write_text("WallPolish: {K_P: 1.0, K_D: 1.0, gravity_compensation: true}\n")
    monkeypatch.setattr(base, "packaged_path", lambda folder, name: tmp_path / f"{name}.yaml")
    with pytest.raises(ValueError, match=r"configs/baselines/pd.yaml has no entry for task 'FineMotion' and no "
                                         r"'default' entry"):
        load_gains("pd", "FineMotion")
    (tmp_path / "pd.yaml").unlink()
    with pytest.raises(ValueError, match=r"config file configs/baselines/pd.yaml not found"):
        load_gains("pd", "WallPolish")


def test_gains_missing_in_a_call_are_named():
    with pytest.raises(ValueError, match=r"pd.K_D is missing \(required\); pd.gravity_compensation is missing"):
        controller_class("pd")(K_P=100.0)
    with pytest.raises(ValueError, match=r"slotine_li.Gamma must be a finite number or a list of 7 finite numbers"):
        make_controller("slotine_li", Gamma=[1.0, 2.0])


# --- the shared value types ------------------------------------------------------------------------
class _Example(StrictModel):
    x: real(0.0, 10.0, low_open=True, unit="m")
    n: integer(1, 5)
    flag: Bool
    kind: choice(1, -1)
    p: pair(-1.0, 1.0)
    v: vector(3, 0.0)
    r: ranged(0.0, 2.0, unit="N")


GOOD = {"x": 1, "n": 2, "flag": False, "kind": -1, "p": (0.5, -0.5), "v": 2.0, "r": [0.5, 1.5]}


def test_value_types_accept_what_they_say():
    ok = validate(_Example, GOOD, "E")
    assert (ok.x, ok.n, ok.flag, ok.kind, ok.p, ok.v, ok.r) == (1.0, 2, False, -1, (0.5, -0.5), (2.0,) * 3, (0.5, 1.5))
    assert validate(_Example, {**GOOD, "r": [1.0, 1.0]}, "E").r == 1.0
    with pytest.raises(ValueError, match="frozen"):
        ok.x = 2.0


@pytest.mark.parametrize(("field", "value", "message"), [
    ("x", True, "E.x must be a finite number in (0, 10] m, got True"),
    ("x", "1", "E.x must be a finite number in (0, 10] m, got '1'"),
    ("x", math.nan, "got nan"),
    ("x", 0.0, "got 0.0"),
    ("n", 2.0, "E.n must be an integer in [1, 5], got 2.0"),
    ("n", True, "E.n must be an integer"),
    ("flag", 1, "E.flag must be true or false, got 1"),
    ("kind", True, "E.kind must be one of 1, -1, got True"),
    ("p", [0.0], "E.p must be a list of 2 finite numbers in [-1, 1]"),
    ("p", [0.0, 0.0, 0.0], "E.p must be a list of 2"),
    ("v", [1.0, -1.0, 1.0], "E.v must be a finite number or a list of 3 finite numbers >= 0"),
    ("r", [1.5, 0.5], "E.r must be a finite number in [0, 2] N or a [low, high] range of them (low <= high)"),
    ("r", {"a": 1}, "E.r must be a finite number"),
])
def test_value_types_reject_with_the_field_and_what_is_allowed(field, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        validate(_Example, {**GOOD, field: value}, "E")


def test_unknown_and_missing_keys_are_named_with_the_allowed_ones():
    with pytest.raises(ValueError, match=r"2 errors: E.flag is missing \(required\); E.bogus is not a known field; "
                                         r"allowed: \['x', 'n', 'flag'"):
        validate(_Example, {**{k: v for k, v in GOOD.items() if k != "flag"}, "bogus": 1}, "E")


def test_every_scenario_field_is_in_the_schema():
    names = set()
    for section, field in ScenarioBody.model_fields.items():
        model = next(a for a in (field.annotation, *getattr(field.annotation, "__args__", ())) if isinstance(a, type)
                     and issubclass(a, BaseModel))
        for key, sub in model.model_fields.items():
            inner = next((a for a in (sub.annotation, *getattr(sub.annotation, "__args__", ())) if isinstance(a, type)
                          and issubclass(a, BaseModel)), None)
            names |= {f"{section}.{key}.{k}" for k in inner.model_fields} if inner else {f"{section}.{key}"}
    assert names - {"model_error.base"} == set(FIELDS)
    for key, spec in FIELDS.items():
        assert spec.low is not None and spec.high is not None, f"{key} has no range"


# --- the YAML reader -------------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "message"), [
    ("sensor: {force_noise: [0.1,\n", "is not valid YAML: line"),
    ("sensor: !!python/object/apply:os.system ['true']\n", "could not determine a constructor for the tag"),
    ("sensor: {force_noise: 0.1}\nsensor: {force_noise: 0.2}\n", "found duplicate key 'sensor'"),
])
def test_bad_yaml_is_a_value_error_naming_the_file(tmp_path, text, message):
    path = tmp_path / "mine.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=re.escape(f"config file {path}") + ".*" + re.escape(message)):
        load_scenario(str(path))
    with pytest.raises(ValueError, match=re.escape(message)):
        ConstrainedArmEnv("WallPolish", scenario=str(path))


def test_missing_scenario_file_is_named(tmp_path):
    with pytest.raises(ValueError, match=re.escape(f"config file {tmp_path / 'none.yaml'} not found")):
        load_scenario(str(tmp_path / "none.yaml"))


def test_packaged_configs_are_found_by_importlib_resources():
    assert config_files.packaged_names("tasks") == tuple(sorted((*TASKS, *PANDA_TASK_NAMES)))
    assert set(config_files.packaged_names("baselines")) == set(controller_names())
    assert {"sac", "ppo", "residual_sac", "residual_ppo"} <= set(config_files.packaged_names("agents"))
    with pytest.raises(ValueError, match=r"no configs/tasks/Nope.yaml in the installed package; known: "):
        config_files.packaged_path("tasks", "Nope")
    with pytest.raises(ValueError, match=r"no configs/nothing/ folder"):
        config_files.packaged_names("nothing")


def test_pyproject_ships_every_package_and_config_folder():
    """The explicit package list of pyproject.toml names every package directory and every
    configs/ sub-folder (a folder left out would be missing from the wheel)."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    assert setuptools["package-dir"] == {"constrained_envs.configs": "configs"}
    found = {".".join(p.parent.relative_to(REPO).parts) for top in ("constrained_envs", "baselines", "agents")
             for p in (REPO / top).rglob("__init__.py")}
    folders = {f"constrained_envs.configs.{p.name}" for p in (REPO / "configs").iterdir()
               if p.is_dir() and any(p.glob("*.yaml"))}
    assert listed == found | folders | {"constrained_envs.configs"}
    assert setuptools["package-data"]["constrained_envs.configs"] == ["*/*.yaml"]
