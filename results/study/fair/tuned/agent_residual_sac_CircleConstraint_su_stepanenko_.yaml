# agent:residual_sac/CircleConstraint[su_stepanenko]: best of 24 trials (trial 16, objective 0.585096); written by constrained-study fair
batch_size: 128
ent_coef: auto_1.0
env_kwargs.residual_scale: 0.13784156128149777
gamma: 0.9793547653275207
gradient_steps: 8
learning_rate: 0.0023668232492526056
policy_kwargs.log_std_init: -2.0935531421712708
policy_kwargs.net_arch:
- 256
- 256
tau: 0.0026300411564296597
