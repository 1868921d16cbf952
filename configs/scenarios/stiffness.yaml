# Compliant tool-surface contact (N/m) with critical damping 2 sqrt(k m_eff),
# m_eff the arm's normal effective mass at the start pose (SPEC §6).
description: compliant contact 3e4 and 1e5 N/m, critically damped
scenarios:
  stiffness_3e4:
    contact: {stiffness: 3.0e+4}
  stiffness_1e5:
    contact: {stiffness: 1.0e+5}
