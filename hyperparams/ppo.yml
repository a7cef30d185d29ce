# RL Baselines3 Zoo hyperparameters for the clearance-env design environments (PPO).
# Episodes are one step long, so the advantage is the reward minus the value (gae_lambda and gamma do not matter).
SliderCrankClearance-v1: &ppo-design
  n_timesteps: 2000
  policy: "MlpPolicy"
  n_envs: 1
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64])"

SliderCrankClearanceContextual-v1: &ppo-contextual
  <<: *ppo-design
  n_timesteps: 5000

SliderCrankClearanceContextualAll-v1:
  <<: *ppo-contextual

# deprecated v0 ids (same hyperparameters)
SliderCrankClearance-v0:
  <<: *ppo-design

SliderCrankClearanceContextual-v0:
  <<: *ppo-contextual
