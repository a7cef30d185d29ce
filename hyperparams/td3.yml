# RL Baselines3 Zoo hyperparameters for the clearance-env design environments (TD3, with Gaussian action noise:
# without it a deterministic actor explores nothing in a one-step problem).
SliderCrankClearance-v1: &td3-design
  n_timesteps: 2000
  policy: "MlpPolicy"
  learning_starts: 100
  batch_size: 64
  buffer_size: 20000
  learning_rate: !!float 1e-3
  noise_type: "normal"
  noise_std: 0.2
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"

SliderCrankClearanceContextual-v1: &td3-contextual
  <<: *td3-design
  n_timesteps: 5000

SliderCrankClearanceContextualAll-v1:
  <<: *td3-contextual

# deprecated v0 ids (same hyperparameters)
SliderCrankClearance-v0:
  <<: *td3-design

SliderCrankClearanceContextual-v0:
  <<: *td3-contextual
