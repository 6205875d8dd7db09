"""Train the reach agent with RLlib's PPO for a few iterations: the same env as `selfdisc train`.

The env is `SelfDiscoverReach-v0` (``agents/training/zoo.py``): the whole training stack of
`selfdisc train` as one env, one step per decision (push a working-memory protoobject, or sweep), the
perception's intrinsic reward. RLlib's default encoders take a flat ``Box`` observation, not this
``Dict`` (self map, object table, proprioception), so a `FlattenObservations` env-to-module connector
flattens it. Needs the ``[ray]`` extra (``pip install 'selfdisc-gym[ray]'``)::

    python examples/rllib_reach.py                      # 3 iterations of 64 decisions, local Ray
    python examples/rllib_reach.py --iterations 20 --batch 256 --env-runners 2

Prints, per iteration, the decisions sampled so far and the mean return of the episodes finished.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from typing import Any

ENV = "SelfDiscoverReach-v0"


def make_env(config: dict[str, Any]) -> Any:
    """RLlib's env creator: the training stack with ``config``'s keywords (``zoo.make_training_env``)."""
    from selfdisc_gym.agents.training.zoo import make_training_env

    return make_training_env(**dict(config))


def flatten(env: Any, spaces: Any = None, device: Any = None) -> Any:
    """The env-to-module connector: the Dict observation flattened into one vector."""
    from ray.rllib.connectors.env_to_module import FlattenObservations

    return FlattenObservations()


def build(args: argparse.Namespace) -> Any:
    """The PPO algorithm of ``args``."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.tune.registry import register_env

    register_env(ENV, make_env)
    config = (
        PPOConfig()
        .environment(ENV, env_config={"episode_steps": args.episode_steps})
        .env_runners(
            num_env_runners=args.env_runners,
            num_envs_per_env_runner=1,
            env_to_module_connector=flatten,
        )
        .training(
            train_batch_size_per_learner=args.batch,
            minibatch_size=min(args.batch, 32),
            num_epochs=args.epochs,
            lr=3e-4,
            gamma=0.9,  # as selfdisc train's reach options (training/settings.py)
            entropy_coeff=0.01,
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[128, 128]))
        .debugging(seed=args.seed)
    )
    return config.build_algo()


def main(argv: list[str] | None = None) -> list[dict[str, float]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3, help="training iterations (default: 3)")
    parser.add_argument("--batch", type=int, default=64, help="decisions per iteration (default: 64)")
    parser.add_argument("--epochs", type=int, default=2, help="SGD epochs per iteration (default: 2)")
    parser.add_argument("--episode-steps", type=int, default=450, help="frames per training episode (default: 450)")
    parser.add_argument("--env-runners", type=int, default=0, help="remote env runners, 0: sample here (default: 0)")
    parser.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    args = parser.parse_args(argv)
    for name in ("iterations", "batch", "epochs", "episode_steps"):
        if getattr(args, name) < 1:
            raise SystemExit(f"--{name.replace('_', '-')}: expected a positive number, got {getattr(args, name)}")

    import ray

    started = not ray.is_initialized()
    if started:
        ray.init(include_dashboard=False, logging_level=logging.WARNING)  # or the cluster RAY_ADDRESS names
    history = []
    try:
        algo = build(args)
        t0 = time.perf_counter()
        for i in range(1, args.iterations + 1):
            result = algo.train()
            runners = result.get("env_runners", {})
            row = {
                "iteration": float(i),
                "decisions": float(runners.get("num_env_steps_sampled_lifetime", math.nan)),
                "episode_return_mean": float(runners.get("episode_return_mean", math.nan)),
                "wall_s": round(time.perf_counter() - t0, 1),
            }
            history.append(row)
            print(
                f"iteration {i}: {row['decisions']:.0f} decisions, mean episode return "
                f"{row['episode_return_mean']:.3f}, {row['wall_s']:.0f} s",
                flush=True,
            )
        algo.stop()
    finally:
        if started:
            ray.shutdown()
    return history


if __name__ == "__main__":
    main()
