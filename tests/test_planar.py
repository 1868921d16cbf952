"""The plain-float hot-path math (constrained_envs.model.planar) against the numpy model it serves.

The numpy single-point functions are built from the plain-float ones, so they
must agree bit for bit; the batch functions evaluate sin/cos with numpy's
vectorised kernels (not libm: their last bit depends on the CPU's SIMD level)
and the constraint methods use other operation orders, so they agree to
round-off (a few ulp), never asserted bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from spec_arm import SPEC_ARM

from constrained_envs.model import (
    CircleConstraint,
    PlaneConstraint,
    jacobian,
    jacobian_dot,
    pinv_T,
    pinv_T_dot,
    regressor,
    tool_position,
)
from constrained_envs.model.kinematics import forward_kinematics_batch, tool_positions
from constrained_envs.model.planar import (
    constraint_geometry,
    constraint_pinv,
    regressor_entries,
    regressor_times,
    regressor_transpose_times,
    tool_kinematics,
    tool_motion,
    tool_point,
)

ARM = SPEC_ARM
SURFACES = [
    PlaneConstraint(dependent_joint=1, offset=0.002, normal=(1.0, 0.0), distance=1.2),
    PlaneConstraint(dependent_joint=0, offset=0.0, normal=(0.6, 0.8), distance=0.9),
    CircleConstraint(dependent_joint=1, offset=0.0, radius=1.385),
]


def _samples(seed: int, n: int = 20):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform([-1.5, 0.3], [1.5, 2.5]), rng.normal(size=2)


def test_numpy_kinematics_is_the_plain_float_one_bit_for_bit():
    for q, dq in _samples(0):
        x, z, *J = tool_kinematics(ARM.l1, ARM.l2, *q, *dq)[:6]
        assert tuple(tool_position(ARM, q)) == tool_point(ARM.l1, ARM.l2, *q) == (x, z)
        assert tuple(jacobian(ARM, q).ravel()) == tuple(J)
        assert tuple(jacobian_dot(ARM, q, dq).ravel()) == tool_kinematics(ARM.l1, ARM.l2, *q, *dq)[6:]
        p, dp, _ = forward_kinematics_batch(ARM, q[None], dq[None], np.zeros((1, 2)))
        # numpy's sin/cos against libm's: equal to a few ulp (values are O(1 m), O(1 m/s))
        np.testing.assert_allclose(tool_motion(ARM.l1, ARM.l2, *q, *dq), [*p[0], *dp[0]], rtol=0, atol=1e-15)
        np.testing.assert_allclose(tool_positions(ARM, q[None])[0], (x, z), rtol=0, atol=1e-15)  # metrics' batch form
        np.testing.assert_allclose(dp[0], jacobian(ARM, q) @ dq, rtol=0, atol=1e-14)


def test_regressor_entries_match_the_numpy_regressor():
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, dq, v, a, w, th = (rng.normal(size=n) for n in (2, 2, 2, 2, 2, 7))
        g = 9.81
        Y = regressor(q, dq, v, a, g)
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        gc1, gc12 = g * math.cos(q[0]), g * math.cos(q[0] + q[1])
        y = regressor_entries(c2, s2, *dq, *v, *a)
        assert (Y[0, 1], Y[0, 2], Y[1, 2]) == y  # the numpy regressor is built from these entries
        np.testing.assert_allclose(regressor_times(y, gc1, gc12, *v, a[0], th), Y @ th, atol=1e-12)
        np.testing.assert_allclose(regressor_transpose_times(y, gc1, gc12, *v, a[0], *w), Y.T @ w, atol=1e-12)


@pytest.mark.parametrize("surface", SURFACES)
def test_float_surface_geometry_is_the_numpy_one(surface):
    for q, _ in _samples(2):
        p = tool_position(ARM, q)
        assert tuple(surface.gradient(p)) == surface.normal_at(*p)
        assert tuple(surface.hessian(p).ravel()) == surface.hessian_at(*p)
        if isinstance(surface, CircleConstraint):  # the closed forms of the numpy model
            rho = math.hypot(*p)
            np.testing.assert_allclose(surface.gradient(p), -p / rho, rtol=1e-15)
            np.testing.assert_allclose(surface.hessian(p), -(np.eye(2) / rho - np.outer(p, p) / rho**3),
                                       rtol=1e-14)


@pytest.mark.parametrize("surface", SURFACES)
def test_fused_geometry_matches_constraint_methods(surface) -> None:
    for q, dq in _samples(3):
        phi, J1, J2, dJ1, dJ2, Q1, Q2, dQ1, dQ2 = constraint_geometry(surface, ARM.l1, ARM.l2, *q, *dq)
        J, dJ = surface.J_phi(ARM, q), surface.dJ_phi(ARM, q, dq)
        np.testing.assert_allclose(phi, surface.phi(ARM, q), atol=1e-14)
        np.testing.assert_allclose([J1, J2], J, atol=1e-13)
        np.testing.assert_allclose([dJ1, dJ2], dJ, atol=1e-13)
        np.testing.assert_allclose([Q1, Q2], surface.Q(ARM, q)[:, 0], atol=1e-12)
        np.testing.assert_allclose([dQ1, dQ2], surface.dQ(ARM, q, dq)[:, 0], atol=1e-11)
        Jp1, Jp2, dJp1, dJp2 = constraint_pinv(J1, J2, dJ1, dJ2)
        np.testing.assert_allclose([Jp1, Jp2], pinv_T(J), atol=1e-12)
        np.testing.assert_allclose([dJp1, dJp2], pinv_T_dot(J, dJ), atol=1e-11)


def test_fused_geometry_rejects_a_singular_dependent_joint():
    wall = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.0), distance=1.2)
    with pytest.raises(ValueError, match="dependent joint q2 is singular"):
        constraint_geometry(wall, ARM.l1, ARM.l2, 0.0, 0.0, 0.0, 0.0)  # straight arm along x: J_phi = 0
