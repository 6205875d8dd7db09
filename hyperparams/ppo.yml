# rl-zoo3 hyperparameters for SelfDiscover-v0 with the perception wrapper: the same pipeline and PPO
# settings as `selfdisc train` (defaults), so that
#
#   python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym --env SelfDiscover-v0 \
#       --conf-file hyperparams/ppo.yml --vec-env subproc --seed 0
#
# trains the same agent (rl_zoo3 is optional, not a dependency of selfdisc-gym). Wrappers apply in
# order, the first innermost:
#   SceneSampler            a training scene per episode (held-out scenes: paper-6 ... paper-10)
#   perception_with_reward  SelfPerception (default perception) with the chosen intrinsic terms
#                           (selfdisc_gym.wrappers.SelfPerception configured; see docs/TRAINING.md)
#   DiscoveryLog            ground-truth discovery into info for logs only (never reward or observation)
#   HandTargetAction        the policy picks hand targets; a fixed IK controller moves the arm
#   PolicyObservation       the policy's input: self map, object table, proprioception
#   ActionRepeat            each decision held 5 frames (6 Hz)
#   TimeLimit               60 decisions = 300 frames per training episode (the evaluation uses 900)
# n_timesteps counts decisions (one decision = 5 frames).
SelfDiscover-v0:
  env_wrapper:
    - selfdisc_gym.agents.scene_sampler.SceneSampler:
        scenes: ["random", "paper-1", "paper-2", "paper-3", "paper-4", "paper-5"]
    - selfdisc_gym.agents.reward_overrides.perception_with_reward:
        terms: ["usable_info", "certain_bonus"]
    - selfdisc_gym.agents.discovery_log.DiscoveryLog
    - selfdisc_gym.agents.hand_action.HandTargetAction
    - selfdisc_gym.agents.observation.PolicyObservation
    - selfdisc_gym.agents.action_repeat.ActionRepeat:
        repeat: 5
    - gymnasium.wrappers.TimeLimit:
        max_episode_steps: 60
  n_envs: 2
  n_timesteps: !!float 1e4
  policy: 'MultiInputPolicy'
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-0.5)"
