# rl-zoo3 hyperparameters for SelfDiscover-v0 with the perception wrapper: the same pipeline and PPO
# settings as `selfdisc train` (defaults: reach options), so that
#
#   python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym --env SelfDiscover-v0 \
#       --conf-file hyperparams/ppo.yml --vec-env subproc --seed 0
#
# trains the same agent (rl_zoo3 is optional, not a dependency of selfdisc-gym). Wrappers apply in
# order, the first innermost:
#   TimeLimit               450 frames per training episode (the evaluation uses the registered 900)
#   SceneSampler            a training scene per episode (held-out scenes: paper-6 ... paper-10)
#   perception_with_reward  SelfPerception (default perception) with the chosen intrinsic terms
#                           (selfdisc_gym.wrappers.SelfPerception configured; see docs/TRAINING.md)
#   DiscoveryLog            ground-truth discovery into info for logs only (never reward or observation)
#   controlled (reach)      the policy picks a working-memory protoobject to push, or a sweep; a fixed
#                           controller plays the whole option (one decision = one push, 60-150 frames)
#   PolicyObservation       the policy's input: self map, object table, proprioception
# n_timesteps counts decisions (options). The network is SB3's MultiInputPolicy, as with
# `selfdisc train` (its default, --policy-net mlp): rl-zoo3 names only SB3's own policies, so the slot
# network of `--policy-net slot`, SlotPolicy (selfdisc_gym.agents.policies.slot), is not available here.
SelfDiscover-v0:
  env_wrapper:
    - gymnasium.wrappers.TimeLimit:
        max_episode_steps: 450
    - selfdisc_gym.agents.training.scenes.SceneSampler:
        scenes: ["random", "paper-1", "paper-2", "paper-3", "paper-4", "paper-5"]
    - selfdisc_gym.agents.training.rewards.perception_with_reward:
        terms: ["usable_info", "certain_bonus"]
    - selfdisc_gym.agents.training.discovery.DiscoveryLog
    - selfdisc_gym.agents.training.envs.controlled:
        action: "reach"
    - selfdisc_gym.agents.policies.observation.PolicyObservation
  n_envs: 2
  n_timesteps: !!float 2e3
  policy: 'MultiInputPolicy'
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.9
  gae_lambda: 0.95
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]))"
