"""The sensor model, stage by stage, on hand-computed readings (constrained_envs/sensing.py).

Each expected value is computed here from the documented stages (first-order
low-pass y += α(f − y) → delay → bias → noise row → quantisation
round(y/r)·r; encoder noise on q, velocity noise on dq; the normal force
−∇φ·F of the sensed force at the sensed angles), with numbers chosen so that
no stage can be skipped, reordered or mis-signed unseen.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from constrained_envs.model.constraints import CircleConstraint, PlaneConstraint
from constrained_envs.sensing import DelayLine, Sensor, normal_force_of
from constrained_envs.trace import SENSED_COLUMNS, Trace

L1, L2 = 1.0, 0.8


def test_the_normal_force_is_minus_the_normal_component_of_the_tool_force():
    tilted = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(0.6, 0.8), distance=1.0)
    assert normal_force_of(tilted, L1, L2)(0.3, 0.4, -3.0, -4.0) == pytest.approx(0.6 * 3.0 + 0.8 * 4.0, rel=1e-15)
    assert normal_force_of(tilted, L1, L2)(0.3, 0.4, 2.0, -1.0) == pytest.approx(-(1.2 - 0.8), rel=1e-15)
    circle = CircleConstraint(dependent_joint=1, offset=0.0, radius=1.2)
    q1, q2, fx, fz = 0.4, 1.1, 2.0, -5.0
    p = np.array([L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L1 * math.sin(q1) + L2 * math.sin(q1 + q2)])
    # φ = r − |p|: ∇φ = −p/|p|, so f_n = p·F/|p| at the tool position of q
    assert normal_force_of(circle, L1, L2)(q1, q2, fx, fz) == pytest.approx(p @ [fx, fz] / np.linalg.norm(p),
                                                                           rel=1e-14)
    assert normal_force_of(None, L1, L2)(q1, q2, fx, fz) == 0.0


def test_the_delay_line():
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="DelayLine.steps must be an integer >= 0"):
            DelayLine(bad)
    line = DelayLine(2)
    assert [line.push(v) for v in (1, 2, 3, 4)] == [1, 1, 1, 2]  # the first sample fills the line
    line.clear(fill=9)
    assert [line.push(v) for v in (5, 6, 7)] == [9, 9, 5]
    line.clear()
    assert line.push(8) == 8
    assert [DelayLine(0).push(v) for v in (3, 4)] == [3, 4]


def _plan(**kw):
    base = dict(alpha=None, delay=0, bias=(0.0, 0.0), resolution=0.0, force_noise=None, encoder_noise=None,
                velocity_noise=None)
    return SimpleNamespace(**{**base, **kw})


def _force_only(q1, q2, fx, fz):
    return fx + 10 * fz  # a normal force that tells fx from fz


def test_each_sensor_stage_in_order():
    n = 4
    force_noise = np.array([[0.0, 0.0], [0.01, -0.02], [0.03, 0.04], [-0.05, 0.06], [0.0, 0.0]])
    encoder = np.array([[0.0, 0.0], [1e-3, -2e-3], [3e-3, 4e-3], [0.0, 0.0], [0.0, 0.0]])
    velocity = np.array([[0.0, 0.0], [0.1, 0.2], [-0.3, 0.4], [0.0, 0.0], [0.0, 0.0]])
    plan = _plan(alpha=0.5, delay=1, bias=(0.25, -0.5), resolution=0.1, force_noise=force_noise,
                 encoder_noise=encoder, velocity_noise=velocity)
    record = Trace(8, SENSED_COLUMNS)
    sensor = Sensor(plan, lambda q1, q2, fx, fz: _force_only(q1, q2, fx, fz) + 100 * q1, 1e-3, record)
    m0 = sensor.start(0.1, 0.2, 0.3, 0.4, 2.0, -1.0)
    # filter starts at the reset reading; the delay line is filled with it; bias, no noise on row 0
    assert m0.t == 0.0 and (m0.q1, m0.dq2) == (0.1, 0.4)
    assert (m0.fx, m0.fz) == pytest.approx((round(2.25 / 0.1) * 0.1, round(-1.5 / 0.1) * 0.1), abs=1e-12)
    sensor.load(0, n)
    true_f = [(4.0, -3.0), (6.0, 1.0), (0.0, 2.0)]
    filtered, y = [], (2.0, -1.0)
    for fx, fz in true_f:
        y = (y[0] + 0.5 * (fx - y[0]), y[1] + 0.5 * (fz - y[1]))
        filtered.append(y)
    delayed = [(2.0, -1.0), *filtered[:-1]]  # one sample late, the reset reading first
    for k, (fx, fz) in enumerate(true_f, start=1):
        m = sensor.read(k, 0.1, 0.2, 0.3, 0.4, fx, fz)
        ex = delayed[k - 1][0] + 0.25 + force_noise[k, 0]
        ez = delayed[k - 1][1] - 0.5 + force_noise[k, 1]
        assert m.t == pytest.approx(k * 1e-3, abs=1e-15)
        assert (m.fx, m.fz) == pytest.approx((round(ex / 0.1) * 0.1, round(ez / 0.1) * 0.1), abs=1e-12)
        assert (m.q1, m.q2) == pytest.approx((0.1 + encoder[k, 0], 0.2 + encoder[k, 1]), abs=1e-15)
        assert (m.dq1, m.dq2) == pytest.approx((0.3 + velocity[k, 0], 0.4 + velocity[k, 1]), abs=1e-15)
        assert m.normal_force == pytest.approx(_force_only(0, 0, m.fx, m.fz) + 100 * m.q1, rel=1e-12)
    assert record.length == 4
    np.testing.assert_allclose(record.buffer[3, :7], tuple(m)[1:], atol=0)  # every reading recorded, in order


def test_an_identity_sensor_reads_the_truth():
    sensor = Sensor(_plan(), _force_only, 1e-3)
    assert tuple(sensor.start(0.1, 0.2, 0.3, 0.4, 2.0, -1.0)) == (0.0, 0.1, 0.2, 0.3, 0.4, 2.0, -1.0, -8.0)
    sensor.load(0, 2)
    m = sensor.read(2, 0.5, 0.6, 0.7, 0.8, 3.0, 4.0)
    assert tuple(m) == (0.002, 0.5, 0.6, 0.7, 0.8, 3.0, 4.0, 43.0) and sensor.record is None
