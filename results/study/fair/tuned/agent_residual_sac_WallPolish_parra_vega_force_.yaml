# agent:residual_sac/WallPolish[parra_vega_force]: best of 24 trials (trial 11, objective 0.215301); written by constrained-study fair
batch_size: 256
ent_coef: auto_0.01
env_kwargs.residual_scale: 0.1213035283402354
gamma: 0.9886255283560009
gradient_steps: 8
learning_rate: 0.000825817402148103
policy_kwargs.log_std_init: -2.113276137133025
policy_kwargs.net_arch:
- 64
- 64
tau: 0.0028730444410887653
