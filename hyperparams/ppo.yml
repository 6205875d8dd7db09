# rl-zoo3 hyperparameters for SelfDiscover-v0 with the perception wrapper (same as `selfdisc train`).
#
#   python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym --env SelfDiscover-v0 \
#       -f logs/ --conf-file hyperparams/ppo.yml --vec-env subproc
#
# Wrappers are applied in order, the first innermost: a training scene per episode, the perception
# (intrinsic reward from its beliefs only), discovery bookkeeping for the logs (ground truth into info,
# never into reward or observation), the policy's observation (maps, object table, proprioception),
# and a shorter training episode than the registered 900 steps.
SelfDiscover-v0:
  env_wrapper:
    - selfdisc_gym.agents.scene_sampler.SceneSampler:
        scenes: ["random", "paper-1", "paper-2", "paper-3", "paper-4", "paper-5"]
    - selfdisc_gym.wrappers.SelfPerception
    - selfdisc_gym.agents.discovery_log.DiscoveryLog
    - selfdisc_gym.agents.observation.PolicyObservation
    - gymnasium.wrappers.TimeLimit:
        max_episode_steps: 300
  n_envs: 2
  n_timesteps: !!float 1e5
  policy: 'MultiInputPolicy'
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-0.5)"
