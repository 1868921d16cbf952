"""What every task hands the env and its controllers, against the task YAML (read here with PyYAML) and
closed forms: start states, the point-to-point profile, the controller context, the reference table's
immutability and packing, the paper's force units, and the reference checks' messages."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from constrained_envs.model import tool_position
from constrained_envs.tasks import make_task
from constrained_envs.tasks.base import START_PENETRATION, ReferenceTable, smooth_step_profile

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "tasks"


def _yaml(task: str) -> dict:
    return yaml.safe_load((CONFIGS / f"{task}.yaml").read_text())


def test_start_states_are_the_yaml_ones():
    c = _yaml("CircleConstraint")
    task = make_task("CircleConstraint")
    q0, dq0 = task.initial_state()
    assert q0[0] == pytest.approx(math.radians(c["q1_start_deg"]), abs=1e-15) and np.all(dq0 == 0)
    # just inside the circle centred on joint 1 (by START_PENETRATION), elbow up
    assert np.linalg.norm(tool_position(task.arm, q0)) == pytest.approx(task.radius - START_PENETRATION, abs=1e-12)
    assert q0[1] > 0 and task.radius == pytest.approx(math.sqrt(
        c["arm"]["l1"] ** 2 + c["arm"]["l2"] ** 2 + 2 * c["arm"]["l1"] * c["arm"]["l2"]
        * math.cos(math.radians(c["q2_deg"]))), rel=1e-15)
    other = make_task("CircleConstraint", arm={**c["arm"], "l1": 1.3, "l2": 0.6})  # l1 ≠ 1 shows a wrong power
    q0 = other.initial_state()[0]
    assert np.linalg.norm(tool_position(other.arm, q0)) == pytest.approx(other.radius - START_PENETRATION, abs=1e-12)
    f = _yaml("FineMotion")
    task = make_task("FineMotion")
    q0, dq0 = task.initial_state()
    np.testing.assert_allclose(tool_position(task.arm, q0), [f["mirror_x"] - f["growth_offset"],
                                                            f["path_start_z"] + f["start_offset_z"]], atol=1e-12)
    free = _yaml("FreeMotion")
    q0, dq0 = make_task("FreeMotion").initial_state()
    assert q0.tolist() == free["initial_q"] and dq0.tolist() == [0.0, 0.0] and q0.dtype == float
    p = _yaml("PayloadTracking")
    q0, dq0 = make_task("PayloadTracking").initial_state()
    np.testing.assert_allclose(q0, np.radians(p["q_start_deg"]), atol=1e-15)
    np.testing.assert_allclose(dq0, 0.0, atol=1e-15)


def test_the_smooth_step_profile_is_the_quintic_in_its_window_and_still_outside():
    T = 2.0
    t = np.array([-0.5, 0.0, 0.3, 1.0, 1.7, 2.0, 2.5])
    s, ds, dds = smooth_step_profile(t, T)
    tau = np.clip(t / T, 0, 1)
    np.testing.assert_allclose(s, 10 * tau**3 - 15 * tau**4 + 6 * tau**5, atol=1e-15)
    inside = (t >= 0) & (t <= T)
    np.testing.assert_allclose(ds, np.where(inside, 30 * tau**2 * (1 - tau) ** 2 / T, 0.0), atol=1e-14)
    np.testing.assert_allclose(dds, np.where(inside, 60 * tau * (1 - tau) * (1 - 2 * tau) / T**2, 0.0), atol=1e-14)
    assert s[0] == 0.0 and s[-1] == 1.0 and ds[0] == dds[0] == ds[-1] == dds[-1] == 0.0
    h = 1e-6  # and the rates are the derivatives of the position
    for tm in (0.3, 1.0, 1.7):
        sp, dsp, _ = smooth_step_profile(np.array([tm + h]), T)
        sm, dsm, _ = smooth_step_profile(np.array([tm - h]), T)
        assert ds[t == tm][0] == pytest.approx((sp[0] - sm[0]) / (2 * h), abs=1e-7)
        assert dds[t == tm][0] == pytest.approx((dsp[0] - dsm[0]) / (2 * h), abs=1e-6)


def test_the_controller_context_is_the_task_s():
    task = make_task("WallPolish")
    ctx = task.context(1e-3)
    assert ctx.task == "WallPolish" and ctx.dt == 1e-3 and ctx.constraint == task.controller_constraint
    assert ctx.model == task.arm.with_error(_yaml("WallPolish")["model_error"]) == task.estimated_arm
    assert ctx.model != task.arm
    np.testing.assert_array_equal(ctx.torque_limit, _yaml("WallPolish")["torque_limit"])
    ctx.torque_limit[0] = 0.0
    assert task.torque_limit[0] > 0  # a copy
    other = task.arm.with_error({"m2": 0.5})
    assert task.context(1e-3, model=other).model == other
    ints = make_task("WallPolish", torque_limit=[300, 150])
    assert ints.torque_limit.dtype == np.float64


def test_a_reference_table_is_read_only_and_packs_in_reference_order():
    task = make_task("WallPolish")
    table = task.reference_table(np.array([0.0, 0.5, 1.0]))
    with pytest.raises(ValueError, match="read-only"):
        table.q[0, 0] = 1.0
    r = table.at(1)
    assert (r.t, r.f_d) == (0.5, table.f_d[1]) and type(r.t) is float and type(r.f_d) is float
    packed = table.packed()
    assert packed.shape == (3, 14) and packed[1, 0] == 0.5 and packed[1, 13] == table.f_d[1]
    back = ReferenceTable.from_packed(packed)
    for field in ("t", "q", "dq", "ddq", "x", "dx", "ddx", "f_d"):
        np.testing.assert_array_equal(getattr(back, field), getattr(table, field), err_msg=field)


def test_the_circle_force_in_the_paper_s_units():
    task = make_task("CircleConstraint")
    assert task.to_paper_units(27.7) == pytest.approx(27.7 / (2 * task.radius), rel=1e-15)  # λ of ψ = |p|² − r²


def test_wall_polish_starts_just_beyond_the_wall_plane_and_the_config_dumps_plain_values():
    c = _yaml("WallPolish")
    task = make_task("WallPolish")
    p0 = tool_position(task.arm, task.initial_state()[0])
    assert p0[0] == pytest.approx(c["wall_x"] + START_PENETRATION, abs=1e-12)  # pressing from the first step
    dumped = task.config.model_dump()
    assert dumped["arm"] == c["arm"] and dumped["model_error"] == c["model_error"]
    assert dumped["contact"] == c["contact"]


def test_a_path_near_the_elbow_singularity_is_refused_naming_where():
    with pytest.raises(ValueError) as info:
        make_task("WallPolish", wall_x=1.7995, path_start_z=0.0, path_speed=0.0, start_offset_z=0.0)
    assert str(info.value) == (
        "WallPolish: reference passes near the elbow singularity at t = 0.00 s (|sin q2| = 0.047); move the path "
        "or the surface: it is set by wall_x = 1.7995, path_start_z = 0.0, path_speed = 0.0, duration = 6.0, "
        "elbow = 1, arm.l1 = 1.0, arm.l2 = 0.8")


def test_reference_checks_name_the_fields():
    with pytest.raises(ValueError) as info:
        make_task("WallPolish", wall_x=1.79)  # the path runs along the arm's reach: near the elbow singularity
    text = str(info.value)
    assert "WallPolish" in text and ("singular" in text or "out of reach" in text or "workspace" in text)
    assert "wall_x = 1.79" in text
