# Learn when to broadcast (Discrete(2) per agent and step) over the built-in formation law,
# on training_small, through the native batched JAX adapter. One PPO policy shared by all
# agents; team-shared reward (scenario reward.team_share = 1).
scenario: training_small
action_mode: trigger
adapter: jax
n_envs: 128
total_timesteps: 1500000
seed: 0
checkpoint_every: 250000
log_dir: runs/trigger_training_small
ppo:
  learning_rate: 0.0003
  n_steps: 64
  batch_size: 4096
  n_epochs: 5
  gamma: 0.97
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  net_arch: [64, 64]
