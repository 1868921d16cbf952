# A point mass at the tool centre (on link 2, before the force sensor), unknown to
# the controllers: 0.5 kg from the start, 2 kg from half the episode on.
description: payload 0.5 kg -> 2 kg at half the episode
scenarios:
  payload_jump:
    payload: {mass: 0.5, jump_mass: 2.0, jump_time_fraction: 0.5}
