"""Contact model of the tool against the surface (SPEC §6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Upper bound of the Coulomb coefficient (Bullet clamps the combined friction to 10).
MAX_FRICTION = 10.0


@dataclass(frozen=True)
class ContactModel:
    """Tool–surface contact.

    ``friction``: Coulomb coefficient μ between tool and surface. Bullet
    multiplies the two bodies' ``lateralFriction`` (SPEC §6), so the surface gets
    1.0 and the tool μ. ``stiffness`` (N/m): ``None`` is PyBullet's default hard
    contact, otherwise a compliant spring-damper contact with ``damping`` (N s/m).
    With ``stiffness`` given and ``damping`` ``None`` the damping is critical,
    ``2 sqrt(k m_eff)``, where ``m_eff`` is ``effective_mass`` if given, else the
    arm's effective mass along the surface normal at the pose passed to
    :meth:`ArmSimulation.reset`, ``m_eff = (J_φ H⁻¹ J_φᵀ)⁻¹`` (≈ 6 kg for
    WallPolish on its path).
    """

    friction: float = 0.0
    stiffness: float | None = None
    damping: float | None = None
    effective_mass: float | None = None

    def __post_init__(self) -> None:
        f = self.friction
        if not isinstance(f, (int, float)) or not math.isfinite(f) or not 0.0 <= f <= MAX_FRICTION:
            raise ValueError(f"ContactModel.friction must be in [0, {MAX_FRICTION}], got {f!r}")
        k = self.stiffness
        if k is not None and (not isinstance(k, (int, float)) or not math.isfinite(k) or k <= 0):
            raise ValueError(f"ContactModel.stiffness must be None or finite and > 0, got {k!r}")
        d = self.damping
        if d is not None:
            if not isinstance(d, (int, float)) or not math.isfinite(d) or d < 0:
                raise ValueError(f"ContactModel.damping must be None or finite and >= 0, got {d!r}")
            if k is None:
                raise ValueError(
                    "ContactModel.damping needs a stiffness (hard contact has no damping parameter)"
                )
        m = self.effective_mass
        if m is not None and (not isinstance(m, (int, float)) or not math.isfinite(m) or m <= 0):
            raise ValueError(
                f"ContactModel.effective_mass must be None or finite and > 0, got {m!r}"
            )

    @property
    def compliant(self) -> bool:
        """True when the contact is a spring-damper (``stiffness`` given)."""
        return self.stiffness is not None

    def resolved_damping(self, effective_mass: float) -> float:
        """Contact damping (N s/m) used with ``stiffness``; ``effective_mass`` (kg) is the
        arm's normal effective mass, used only when both ``damping`` and
        ``self.effective_mass`` are ``None``."""
        if self.stiffness is None:
            raise ValueError("hard contact (stiffness None) has no damping")
        if self.damping is not None:
            return float(self.damping)
        m = self.effective_mass if self.effective_mass is not None else effective_mass
        return 2.0 * math.sqrt(self.stiffness * m)
