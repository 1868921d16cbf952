"""The scenario part of :class:`~constrained_envs.env.ConstrainedArmEnv` (SPEC §5 perturbations).

:class:`ScenarioMixin` holds what the env does only when a scenario is active:
the task-dependent checks of a scenario, applying one episode's draw at reset
(contact, surface, payload, torque scale, the controllers' model), the
physics-step loop with the sensor pipeline and disturbances, and the extra
trace arrays. It works on the env's own attributes (``sim``, ``task``,
``_trace``, ``_plan``, ...) and has no state of its own; the nominal fast path
stays in ``env.py``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from constrained_envs.interfaces import Measurement, measurement_from_row
from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.scenarios import Scenario
from constrained_envs.scenarios.runtime import base_contact, check_start, plan_episode
from constrained_envs.sim import ContactModel


class ScenarioMixin:
    """Scenario methods of the environment (see the module docstring)."""

    def _check_scenario(self, scn: Scenario, n_phys: int) -> float | None:
        """Task-dependent checks of a scenario; returns the payload position (m) or None."""
        delay = scn.params.get("sensor.force_delay", 0)
        high = delay[1] if isinstance(delay, tuple) else delay
        if high > n_phys:
            raise ValueError(f"scenario {scn.name!r}: sensor.force_delay ({high} physics steps) is longer than "
                             f"the episode ({n_phys} physics steps)")
        cutoff = scn.params.get("sensor.force_cutoff")
        if cutoff is not None and (cutoff[1] if isinstance(cutoff, tuple) else cutoff) >= self.sim_hz / 2:
            raise ValueError(f"scenario {scn.name!r}: sensor.force_cutoff must be below the Nyquist "
                             f"frequency {self.sim_hz / 2} Hz")
        if scn.has("surface") and "surface.tilt" in scn.params and self.task.surface is not None \
                and not isinstance(self.task.surface, PlaneConstraint):
            raise ValueError(f"scenario {scn.name!r}: surface.tilt applies to plane surfaces only, "
                             f"not to {self.task.name}'s {type(self.task.surface).__name__}")
        check_start(scn, self.task)
        if not scn.has("payload"):
            return None
        position = scn.params.get("payload.position", self.task.arm.l2)
        if position > self.task.arm.l2:
            raise ValueError(f"scenario {scn.name!r}: payload.position {position} m is beyond link 2 "
                             f"(l2 = {self.task.arm.l2} m)")
        return float(position)

    def _check_members(self, n_phys: int) -> tuple[ContactModel, float | None]:
        """Checks of a list of scenarios sharing one simulation; returns its contact and payload position."""
        task_contact = ContactModel(**self.task.config.contact)
        self._member_contacts = tuple(base_contact(m, self.task.config.contact) if m.has("contact")
                                      else task_contact for m in self.scenarios)
        kinds = {c.compliant for c in self._member_contacts}
        if len(kinds) > 1:
            raise ValueError("the scenarios of a list must agree on hard vs compliant contact (one simulation): "
                             + ", ".join(f"{m.name}: {'compliant' if c.compliant else 'hard'}"
                                         for m, c in zip(self.scenarios, self._member_contacts)))
        positions = {m.name: self._check_scenario(m, n_phys) for m in self.scenarios if not m.is_nominal}
        payload = {p for p in positions.values() if p is not None}
        if len(payload) > 1:
            raise ValueError(f"the scenarios of a list must share one payload.position (m): "
                             f"{ {k: v for k, v in positions.items() if v is not None} }")
        return self._member_contacts[0], (payload.pop() if payload else None)

    def _model_error_values(self, error: dict[str, float] | None) -> dict[str, float]:
        error = self.task.config.model_error if error is None else error
        return {f"model_error.{k}": float(v) for k, v in sorted(error.items())}

    def scenario_info(self) -> dict[str, Any]:
        """``{"name": scenario name, "values": {flat drawn values}}`` of the current episode (a copy)."""
        return {"name": self._scenario_info["name"], "values": dict(self._scenario_info["values"])}

    def _apply_scenario(self, scn: Scenario | None = None) -> None:
        """Draw the scenario's values with ``np_random`` and apply them (before ``sim.reset``).

        ``scn`` (default the active scenario) is a list member: the simulation's contact and
        payload, which a previous member may have changed, are restored where it sets none."""
        member = scn is not None
        scn = self._scn if scn is None else scn
        plan = self._plan = plan_episode(scn, scn.draw(self.np_random), task=self.task, dt=self.dt,
                                         n_phys=self.max_steps * self.substeps, contact=self._base_contact,
                                         rng=self.np_random)
        self._estimated_arm = self.task.arm.with_error(plan.model_error)
        if plan.contact is not None:
            self.sim.set_contact(plan.contact)
        elif member:
            self.sim.set_contact(self._base_contact)
        if plan.surface is not None and plan.surface is not self._nominal_surface:
            self.sim.set_surface(plan.surface)
        elif self._nominal_surface is not None:
            self.sim.set_surface(self._nominal_surface)
        surface = self._surface = plan.surface
        self._surface_normal = tuple(surface.normal) if isinstance(surface, PlaneConstraint) else None
        if self._collision_plane is not None:
            self._collision_plane = (*surface.normal, surface.distance)
        if plan.payload_mass is not None:
            self.sim.set_payload_mass(plan.payload_mass)
        elif member and self.sim.payload_position is not None:
            self.sim.set_payload_mass(0.0)
        lim = self._limit * plan.torque_scale
        self._applied_limit = (float(lim[0]), float(lim[1]))
        if plan.contact is not None and plan.contact.compliant and "contact.damping" not in plan.values:
            m_eff = plan.contact.effective_mass or self.sim.normal_effective_mass(self.task.initial_state()[0])
            plan.values["contact.damping"] = plan.contact.resolved_damping(m_eff)
        self._scenario_info = {"name": scn.name, "values": dict(plan.values)}

    def _run_physics_scenario(self, a: tuple[float, float]) -> tuple:
        """:meth:`_run_physics` with a scenario acting inside the loop.

        Per physics step: the payload change at its step; the command clipped at
        ``torque_scale · limit`` (a non-finite prior torque or state stops the
        loop, as there); the disturbance torque added (not clipped, not
        in the trace's ``tau``); the true readings into the trace; the sensed
        reading (:meth:`_sense`) into the prior's :class:`Measurement`. Returns
        the sums of :meth:`_run_physics` (true state) plus the sensed
        ``(force x, force z, normal force)`` sums.
        """
        sim, trace, dt, prior, plan = self.sim, self._trace, self.dt, self.prior, self._plan
        lim0, lim1 = float(self._limit[0]), float(self._limit[1])
        L0, L1 = self._applied_limit
        scale = self.residual_scale if prior is not None else 1.0
        u0, u1 = scale * lim0 * a[0], scale * lim1 * a[1]
        t0, t1 = min(max(u0, -L0), L0), min(max(u1, -L1), L1)
        saturated = float(t0 != u0 or t1 != u1)
        plane = self._collision_plane
        l1, l2 = self.task.arm.l1, self.task.arm.l2
        jump = plan.jump_step
        k0 = self._k
        self._load_rows(k0, self.substeps)
        dist = self._dist_rows
        sensed = self._sensed
        contact = fx_sum = fz_sum = fn_sum = effort = w_max = sx_sum = sz_sum = sn_sum = 0.0
        collisions, finite = 0, True
        k = self._k
        row = s = None
        for _ in range(self.substeps):
            if prior is not None:
                p = self._prior_tau if k == self._prior_k else self._prior_torque(k)
                c0, c1 = float(p[0]) + u0, float(p[1]) + u1
                if not (math.isfinite(c0) and math.isfinite(c1)):  # never applied: "unstable"
                    finite = False
                    break
                t0, t1 = min(max(c0, -L0), L0), min(max(c1, -L1), L1)
                saturated = float(t0 != c0 or t1 != c1)
            if k == jump:
                sim.set_payload_mass(plan.jump_mass)
            if dist is not None:
                d0, d1 = dist[k - k0]
                sim.step((t0 + d0, t1 + d1))
            else:
                sim.step((t0, t1))
            q1, q2, w1, w2, fx, fz = sim.readings()
            cf = sim.contact_normal_force()
            if not math.isfinite(q1 + q2 + w1 + w2 + fx + fz + cf):  # not recorded, as there
                finite = False
                break
            k += 1
            fn = self._normal_force(q1, q2, fx, fz)
            row = (k * dt, q1, q2, w1, w2, fx, fz, fn, t0, t1, saturated, cf)
            trace.append(row)
            contact += cf
            fx_sum += fx
            fz_sum += fz
            fn_sum += fn
            effort += (t0 / lim0) ** 2 + (t1 / lim1) ** 2
            w_max = max(w_max, abs(w1), abs(w2))
            if plane is not None:
                n0, n1, c = plane
                x, z = l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
                collisions += cf > 0.0 or n0 * x + n1 * z - c >= 0.0
            s = self._sense(k, q1, q2, w1, w2, fx, fz)
            sx_sum += s[5]
            sz_sum += s[6]
            sn_sum += s[7]
            if sensed is not None:
                sensed.append(s[1:])
            if prior is not None:
                self._measurement = measurement_from_row(s)
        if row is not None:
            self._true_measurement = measurement_from_row(row)
            if prior is None:
                self._measurement = measurement_from_row(s)
        self._k = k
        return (contact, fx_sum, fz_sum, fn_sum, w_max, collisions, finite, effort, sx_sum, sz_sum, sn_sum)

    def _load_rows(self, k: int, n: int) -> None:
        """Plain-float rows of the precomputed tables for physics steps ``k .. k + n − 1``
        (disturbance) and readings ``k + 1 .. k + n`` (noise)."""
        plan = self._plan
        self._dist_rows = plan.disturbance[k:k + n].tolist() if plan.disturbance is not None else None
        self._rows_start = k + 1
        for name in ("force_noise", "encoder_noise", "velocity_noise"):
            table = getattr(plan, name)
            setattr(self, f"_{name}_rows", table[k + 1:k + 1 + n].tolist() if table is not None else None)

    def _sense(self, k: int, q1: float, q2: float, w1: float, w2: float, fx: float, fz: float) -> tuple:
        """The sensed row ``(t, q1, q2, dq1, dq2, fx, fz, f_n)`` after physics step ``k`` from the
        true readings: force low-pass → delay → bias → noise → quantisation; encoder noise on q,
        velocity noise on dq; ``f_n`` with the nominal surface at the sensed q."""
        plan = self._plan
        alpha = plan.alpha
        if alpha is not None:
            yx, yz = self._filtered
            yx += alpha * (fx - yx)
            yz += alpha * (fz - yz)
            self._filtered = (yx, yz)
        else:
            yx, yz = fx, fz
        d = plan.delay
        if d:
            buf = self._delay_buffer
            buf[k % (d + 1)] = (yx, yz)
            yx, yz = buf[(k - d) % (d + 1)]
        bx, bz = plan.bias
        yx += bx
        yz += bz
        j = k - self._rows_start
        if self._force_noise_rows is not None:
            nx, nz = self._force_noise_rows[j]
            yx += nx
            yz += nz
        r = plan.resolution
        if r:
            yx, yz = round(yx / r) * r, round(yz / r) * r
        if self._encoder_noise_rows is not None:
            e1, e2 = self._encoder_noise_rows[j]
            q1, q2 = q1 + e1, q2 + e2
        if self._velocity_noise_rows is not None:
            v1, v2 = self._velocity_noise_rows[j]
            w1, w2 = w1 + v1, w2 + v2
        return (k * self.dt, q1, q2, w1, w2, yx, yz, self._nominal_normal_force(q1, q2, yx, yz))

    def _sense_reset(self, m: Measurement) -> Measurement:
        """Initialise the sensor states with the reset reading and return the sensed reset measurement."""
        fx, fz = float(m.force[0]), float(m.force[1])
        self._filtered = (fx, fz)
        self._delay_buffer = [(fx, fz)] * (self._plan.delay + 1)
        self._load_rows(-1, 1)  # the reset reading is row 0
        s = self._sense(0, float(m.q[0]), float(m.q[1]), float(m.dq[0]), float(m.dq[1]), fx, fz)
        if self._sensed is not None:
            self._sensed.length = 0
            self._sensed.append(s[1:])
        return measurement_from_row(s)

    def _nominal_normal_force(self, q1: float, q2: float, fx: float, fz: float) -> float:
        """``f_n = −∇φ·F`` with the controllers' (nominal) surface; 0 without one."""
        if self._nominal_surface is None:
            return 0.0
        if self._nominal_normal is not None:
            n0, n1 = self._nominal_normal
        else:
            n0, n1 = self._nominal_surface.gradient(self._tool_position(np.array((q1, q2))))
        return -(n0 * fx + n1 * fz)

    def _scenario_trace(self) -> dict[str, np.ndarray]:
        """Extra trace arrays of a scenario episode: sensed readings and the disturbance torque."""
        n = self._trace.length
        out = {}
        if self._sensed is not None:
            b = self._sensed.buffer[:n]
            out.update({"sensed_q": b[:, 0:2].copy(), "sensed_dq": b[:, 2:4].copy(),
                        "sensed_force": b[:, 4:6].copy(), "sensed_f_n": b[:, 6].copy()})
        if self._plan.disturbance is not None:
            d = np.zeros((n, 2))  # row k: the disturbance during the step that led to row k
            d[1:] = self._plan.disturbance[: n - 1]
            out["tau_disturbance"] = d
        return out
