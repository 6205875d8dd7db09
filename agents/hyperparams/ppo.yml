# rl-zoo3 hyperparameters for selfdisc-gym: the same pipeline and PPO settings as `selfdisc train`
# (defaults: reach options). Shipped in the package and read through the env's module, so that
#
#   python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym.agents.training.zoo \
#       --env SelfDiscoverReach-v0 --conf-file selfdisc_gym.agents.training.zoo --vec-env subproc --seed 0
#
# trains the same agent from an install, with no checkout (a checkout may also name this file,
# --conf-file agents/hyperparams/ppo.yml; rl_zoo3 comes with the [zoo] extra), and
#
#   python -m rl_zoo3.enjoy --algo ppo --gym-packages selfdisc_gym.agents.training.zoo \
#       --env SelfDiscoverReach-v0 -f logs -n 20 --env-kwargs video:"'enjoy.mp4'"
#
# replays it, every frame of the camera and the perception overlay into enjoy.mp4. SelfDiscoverReach-v0 (selfdisc_gym.agents.training.zoo) is the whole training stack as one
# registered env, so that rl-zoo3's Monitor wraps it from outside and sees every episode end (an
# env_wrapper list would be applied on top of Monitor). Inside, first innermost:
#   SelfDiscover-v0         limited to episode_steps frames (450 per training episode; the evaluation
#                           uses the registered 900)
#   SceneSampler            a training scene per episode from the proc-train suite (TrainSettings'
#                           suite; scenes: more scenes beside it); never proc-val, proc-test or paper-N
#   SelfPerception          the default perception with the chosen intrinsic reward terms
#                           (reward_terms: discoveries only, certain_bonus at P(usable) = 1/2 and the
#                           novelty of pushing what is not yet believed usable; wrappers/reward.py,
#                           docs/TRAINING.md)
#   DiscoveryLog            ground-truth discovery into info for logs only (never reward or observation)
#   ControllerAction        reach options: the policy picks a working-memory protoobject to push, or a
#                           sweep; a fixed controller plays the whole option (one decision = one push,
#                           60-150 frames) and pays the push novelty (reward term push_novelty)
#   PolicyObservation       the policy's input: self map, object table, proprioception
# n_timesteps counts decisions (options). The network is SB3's MultiInputPolicy, as with
# `selfdisc train` (its default, --policy-net mlp): rl-zoo3 names only SB3's own policies, so the slot
# network of `--policy-net slot`, SlotPolicy (selfdisc_gym.agents.policies.slot), is not available here.
SelfDiscoverReach-v0:
  env_kwargs:
    episode_steps: 450
    scenes: []
    reward_terms: ["certain_bonus", "push_novelty"]
    action: "reach"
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
