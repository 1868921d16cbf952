# Coulomb friction between tool and surface, unknown to the controllers
# (no effect on FreeMotion / PayloadTracking, which have no surface).
description: tool-surface Coulomb friction 0.1, 0.3, 0.6
scenarios:
  friction_0.1:
    contact: {friction: 0.1}
  friction_0.3:
    contact: {friction: 0.3}
  friction_0.6:
    contact: {friction: 0.6}
