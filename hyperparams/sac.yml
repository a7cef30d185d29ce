# RL Baselines3 Zoo hyperparameters for the clearance-env design environments (SAC).
# One design trial per episode (terminated after one step): gamma does not matter, every transition is terminal.
# Train:  python -m rl_zoo3.train --algo sac --env SliderCrankClearanceContextual-v1 --gym-packages clearance_env \
#           --conf-file hyperparams/sac.yml --num-threads 1 -f logs
SliderCrankClearance-v1: &sac-design
  n_timesteps: 2000
  policy: "MlpPolicy"
  learning_starts: 100
  batch_size: 64
  buffer_size: 20000
  learning_rate: !!float 3e-4
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"

SliderCrankClearanceContextual-v1: &sac-contextual
  <<: *sac-design
  n_timesteps: 5000

SliderCrankClearanceContextualAll-v1:
  <<: *sac-contextual

# deprecated v0 ids (same hyperparameters)
SliderCrankClearance-v0:
  <<: *sac-design

SliderCrankClearanceContextual-v0:
  <<: *sac-contextual
