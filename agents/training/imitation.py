"""Behaviour cloning of the scripted ``systematic`` explorer: the starting point of a PPO run.

PPO from random weights spends its first updates learning what a fixed rule already does: push each
attended protoobject once, then sweep. ``selfdisc train --imitate systematic`` starts from that rule
instead, and lets the intrinsic reward improve on it (which slots to skip, when to sweep, when a
second push is worth it):

1. **Demonstrations.** The training workers (the same `SubprocVecEnv`, the same proc-train scenes) are
   stepped for ``imitate_decisions`` decisions with the teacher's choices. The teacher is the
   ``systematic`` rule (`systematic.equally_good`, whose first option `choose` plays) read from the
   policy's own observation: the object table, and the pushes so far
   from ``pushed`` (``min(n, 3) / 3`` is exact for the rule's at most two pushes). Ties go to the lower
   slot where `SystematicReach` takes the lower protoobject id; a retry waits for a sweep, which the
   teacher reads, as the slot policy does, from ``swept`` (without it the clone could not tell a
   retry's moment from a sweep's and swept twice; CHANGELOG, 0.6.0).
2. **Cloning.** The rule ranks several options first when several candidates have had as few
   pushes (`systematic.equally_good`); it plays the first attended, an order a slot-symmetric scorer
   cannot see and that carries no meaning. So the actor is fitted to the set A_n of those options, by
   the log of the probability it gives the set, and the critic to the demonstrations' discounted
   intrinsic returns (Monte Carlo, ``gamma`` of the run; the unfinished episode at the end is cut, so
   its last returns are short), so that PPO's first advantages are not those of a random critic:

       L = -(1/N) sum_n log sum_{a in A_n} pi(a | o_n) + vf_coef * (1/N) sum_n (V(o_n) - G_n)^2,
       G_n = r_n + gamma * G_{n+1} (0 after an episode's end)

   for ``imitate_epochs`` passes of Adam (learning rate ``imitate_lr``, minibatches of the run's
   ``batch_size``, shuffled by a generator seeded from the run's seed).
3. **PPO** then runs as without cloning; its optimizer starts fresh. The demonstrations' decisions do
   not count towards ``--timesteps``.

Everything is drawn from the run's seed, so two runs with the same settings clone the same weights.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from selfdisc_gym.agents.policies.controllers import PUSH_CAP, PUSHED, SWEPT
from selfdisc_gym.agents.policies.systematic import SystematicConfig, equally_good


def teacher_options(
    obs: dict[str, np.ndarray], last_was_sweep: bool, config: SystematicConfig | None = None
) -> list[int]:
    """The options the ``systematic`` rule ranks first for one worker's policy observation (the module
    docstring, 1), the teacher's own choice first.

    Raises:
        ValueError: the observation has no ``objects`` table or no ``pushed`` column.
    """
    if "objects" not in obs or PUSHED not in obs:
        raise ValueError(
            f"imitation: the teacher reads the observation's 'objects' and {PUSHED!r}; got keys {sorted(obs)} "
            "(cloning needs --policy-net slot, which observes the pushes)"
        )
    rows = np.asarray(obs["objects"], dtype=np.float64)
    k = rows.shape[0]
    pushes = np.rint(np.asarray(obs[PUSHED], dtype=np.float64).reshape(-1) * PUSH_CAP).astype(int)
    valid = rows[:, 0] >= 0.5
    ids = np.where(valid, np.arange(k), -1)
    counts = {slot: int(pushes[slot]) for slot in range(k) if valid[slot]}
    return equally_good(rows, ids, counts, last_was_sweep, config or SystematicConfig())


def teacher_choice(obs: dict[str, np.ndarray], last_was_sweep: bool, config: SystematicConfig | None = None) -> int:
    """The option the teacher plays (the first of `teacher_options`)."""
    return teacher_options(obs, last_was_sweep, config)[0]


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """(T, E) Monte Carlo returns of (T, E) rewards, restarting after each ``done`` (0 after the last step)."""
    returns = np.zeros_like(rewards, dtype=np.float64)
    running = np.zeros(rewards.shape[1], dtype=np.float64)
    for t in range(rewards.shape[0] - 1, -1, -1):
        running = rewards[t] + gamma * running * (1.0 - dones[t])
        returns[t] = running
    return returns


def record_demonstrations(venv: Any, decisions: int) -> dict[str, Any]:
    """Step ``venv`` (the run's vec env, not yet reset by the learner) with the teacher for ``decisions``
    decisions in all; return the observations, the teacher's actions, rewards and episode ends.

    Raises:
        ValueError: ``decisions`` < 1, or the observation has no ``swept`` (whether the last decision was
            the sweep, which the rule reads; the reach env with push memory adds it).
    """
    if decisions < 1:
        raise ValueError(f"imitate_decisions must be >= 1, got {decisions}")
    n = int(venv.num_envs)
    steps = -(-int(decisions) // n)
    obs = venv.reset()
    if SWEPT not in obs:
        raise ValueError(f"imitation: the teacher reads the observation's {SWEPT!r}; got keys {sorted(obs)}")
    sweep = int(venv.action_space.n) - 1  # the option after the K slots
    observed: list[dict[str, np.ndarray]] = []
    actions, rewards, dones, accepted = [], [], [], []
    for _ in range(steps):
        swept = np.asarray(obs[SWEPT]).reshape(n, -1)[:, 0] >= 0.5
        options = [teacher_options({key: value[e] for key, value in obs.items()}, bool(swept[e])) for e in range(n)]
        chosen = np.array([first for first, *_ in options])
        good = np.zeros((n, sweep + 1), dtype=bool)
        for e, equal in enumerate(options):
            good[e, equal] = True
        accepted.append(good)
        observed.append({key: np.array(value, copy=True) for key, value in obs.items()})
        obs, reward, done, _ = venv.step(chosen)
        actions.append(chosen)
        rewards.append(np.asarray(reward, dtype=np.float64))
        dones.append(np.asarray(done, dtype=np.float64))
    return {
        "obs": {key: np.stack([o[key] for o in observed]) for key in observed[0]},  # (T, E, ...)
        "actions": np.stack(actions),  # (T, E) the teacher's choices
        "accepted": np.stack(accepted),  # (T, E, K + 1) the options the rule ranks as high as its choice
        "rewards": np.stack(rewards),
        "dones": np.stack(dones),
    }


def clone(model: Any, demos: dict[str, Any], epochs: int, lr: float, seed: int) -> dict[str, float]:
    """Fit ``model.policy`` (an SB3 actor-critic) to ``demos`` (the module docstring, 2); return how often
    its greedy action is one the rule ranks first (``agreement``; it cannot be 1 for a policy that does not
    observe ``swept``, as the rule retries only after a sweep) and the last epoch's mean losses."""
    import torch
    from stable_baselines3.common.utils import obs_as_tensor

    if epochs < 1:
        raise ValueError(f"imitate_epochs must be >= 1, got {epochs}")
    if not (np.isfinite(lr) and lr > 0):
        raise ValueError(f"imitate_lr must be a finite number > 0, got {lr}")
    policy = model.policy
    returns = discounted_returns(demos["rewards"], demos["dones"], float(model.gamma)).reshape(-1)
    obs = {key: value.reshape((-1,) + value.shape[2:]) for key, value in demos["obs"].items()}
    accepted = demos["accepted"].reshape((-1, demos["accepted"].shape[-1]))
    count = len(accepted)
    tensors = obs_as_tensor(obs, policy.device)
    assert isinstance(tensors, dict)  # the reach options' observation is a Dict
    good = torch.as_tensor(accepted, device=policy.device)
    target_returns = torch.as_tensor(returns, dtype=torch.float32, device=policy.device)
    optimizer = torch.optim.Adam(policy.parameters(), lr=float(lr))
    generator = torch.Generator().manual_seed(int(seed))
    batch = max(1, int(getattr(model, "batch_size", 64)))
    vf_coef = float(getattr(model, "vf_coef", 0.5))
    policy.set_training_mode(True)
    actor_loss = value_loss = 0.0
    for _ in range(int(epochs)):
        order = torch.randperm(count, generator=generator)
        sums = np.zeros(2)
        for start in range(0, count, batch):
            idx = order[start : start + batch]
            part = {k: v[idx] for k, v in tensors.items()}
            log_p = policy.get_distribution(part).distribution.logits  # normalised log-probabilities
            a_loss = -torch.logsumexp(log_p.masked_fill(~good[idx], -torch.inf), dim=1).mean()
            v_loss = torch.mean((policy.predict_values(part).flatten() - target_returns[idx]) ** 2)
            loss = a_loss + vf_coef * v_loss
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            sums += np.array([a_loss.item(), v_loss.item()]) * len(idx)
        actor_loss, value_loss = (sums / count).tolist()
    policy.set_training_mode(False)
    with torch.no_grad():
        greedy = policy.get_distribution(tensors).distribution.probs.argmax(dim=1)
    agreement = float(good[torch.arange(count), greedy].float().mean())
    return {
        "decisions": int(count),
        "episodes_ended": int(demos["dones"].sum()),
        "agreement": agreement,
        "actor_loss": float(actor_loss),
        "value_loss": float(value_loss),
        "teacher_sweeps": float(np.mean(demos["actions"] == accepted.shape[-1] - 1)),
    }
