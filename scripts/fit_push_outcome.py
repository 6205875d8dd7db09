"""Fit the push-outcome model `curious` starts from, on the perception's own readings of its pushes.

Runs `curious` with a fresh model (every slot's outcome equally likely: the pushes are chosen by cost
and the candidates' order alone) on the given scenes, labels each push by the perception's reading of it
(`push_outcome.label_push`), fits `push_outcome.OutcomeModel` to all of them and saves it (JSON). No
ground truth is read. Prints the labels' counts and, per label, the fitted heads' mean prediction.
``--data FILE.npz`` also saves the labelled pushes (``features`` (n, F), ``labels`` (n,)); ``--from-data
FILE.npz`` fits to saved ones instead of running episodes. The shipped ``agents/models/push_outcome.json``
came from

    python scripts/fit_push_outcome.py --scenes proc-train-100..proc-train-139 --l2 0.1 \
        --out agents/models/push_outcome.json --data pushes.npz
"""

from __future__ import annotations

import argparse

import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.evaluate import make_env, parse_scenes
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.curious import CuriousReach
from selfdisc_gym.agents.policies.push_outcome import DISPLACED, NO_READING, STAYED, OutcomeModel
from selfdisc_gym.agents.policies.slot_features import FEATURES
from selfdisc_gym.agents.storage import write_npz


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", default="proc-train-100..proc-train-139")
    parser.add_argument("--steps", type=int, default=900)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--members", type=int, default=5)
    parser.add_argument("--l2", type=float, default=0.1)
    parser.add_argument("--out", required=True)
    parser.add_argument("--data", default=None, help="save the labelled pushes to this .npz")
    parser.add_argument("--from-data", default=None, help="fit to the labelled pushes of this .npz")
    parser.add_argument(
        "--holdout", type=float, default=0.0, help="also fit to the first 1 - FRACTION of the pushes and score the rest"
    )
    args = parser.parse_args()
    if args.from_data is not None:
        with np.load(args.from_data, allow_pickle=False) as saved:
            x, y = np.asarray(saved["features"], dtype=np.float64), np.asarray(saved["labels"], dtype=np.int64)
        if x.ndim != 2 or x.shape[1] != len(FEATURES) or y.shape != (x.shape[0],) or not np.isfinite(x).all():
            raise SystemExit(f"--from-data: expected finite features (n, {len(FEATURES)}) and labels (n,)")
    else:
        x, y = collect(args)
    counts = {
        name: int((y == v).sum()) for name, v in (("displaced", DISPLACED), ("stayed", STAYED), ("none", NO_READING))
    }
    print(f"{len(y)} pushes: {counts}")
    model = OutcomeModel.fresh(args.members, args.l2, args.seed)
    model.fit(x, y)
    model.read.settle()
    model.displace.settle()
    model.save(args.out)
    pred = model.predict(x)
    for name, v in (("displaced", DISPLACED), ("stayed", STAYED), ("none", NO_READING)):
        sel = y == v
        if sel.any():
            print(
                f"  {name}: mean P(read) {pred['p_read'][sel].mean():.2f}, "
                f"mean P(displaced | read) {pred['p_displaced'][sel].mean():.2f}"
            )
    print(f"saved {args.out}")
    if args.holdout > 0:
        holdout(x, y, args)


def _log_loss(p: np.ndarray, t: np.ndarray) -> float:
    p = np.clip(p, 1e-6, 1 - 1e-6)
    return float(-np.mean(t * np.log(p) + (1 - t) * np.log(1 - p)))


def holdout(x: np.ndarray, y: np.ndarray, args: argparse.Namespace) -> None:
    """Fit to the first pushes (in scene order), print each head's log-loss on the rest against the
    training share's base rate."""
    cut = int(round((1 - args.holdout) * len(y)))
    model = OutcomeModel.fresh(args.members, args.l2, args.seed)
    model.fit(x[:cut], y[:cut])
    pred = model.predict(x[cut:])
    test, train = y[cut:], y[:cut]
    read = (test != NO_READING).astype(float)
    base_read = float((train != NO_READING).mean())
    print(
        f"held out {len(test)} of {len(y)} pushes: P(read) log-loss {_log_loss(pred['p_read'], read):.3f} "
        f"(base rate {_log_loss(np.full(len(test), base_read), read):.3f})"
    )
    sel = test != NO_READING
    if sel.any():
        disp = (test[sel] == DISPLACED).astype(float)
        base = float((train[train != NO_READING] == DISPLACED).mean())
        print(
            f"  P(displaced | read) log-loss on its {int(sel.sum())} read pushes "
            f"{_log_loss(pred['p_displaced'][sel], disp):.3f} (base rate {_log_loss(np.full(int(sel.sum()), base), disp):.3f})"
        )


def collect(args: argparse.Namespace) -> tuple[np.ndarray, np.ndarray]:
    """Run curious with a fresh model on ``args.scenes``: the (n, F) feature rows and labels of its pushes."""
    if any("test" in s for s in parse_scenes(args.scenes)):
        raise SystemExit("--scenes: the model is fitted on training scenes only, never a test suite")
    env = make_env(args.steps)
    rows, labels = [], []
    for scene in parse_scenes(args.scenes):
        policy = make_policy("curious", env, args.seed)
        assert isinstance(policy, CuriousReach)
        policy.model = OutcomeModel.fresh(args.members, args.l2, args.seed)
        obs_box: dict = {}

        def on_step(step: int, obs: dict, info: dict, events: list, box: dict = obs_box) -> None:
            box["obs"] = obs

        run_episode(env, policy, scene, args.seed, args.steps, on_step=on_step)
        if "obs" in obs_box:  # the last push's reading, at the episode's end
            policy._label_last(policy.driver.observe(obs_box["obs"]), np.asarray(policy.driver.ids()))
        rows += [r for r, _ in policy.log]
        labels += [y for _, y in policy.log]
        print(f"{scene}: {len(policy.log)} pushes, labels {[y for _, y in policy.log]}", flush=True)
    x, y = np.stack(rows), np.array(labels, dtype=np.int64)
    if args.data is not None:
        write_npz(args.data, features=x, labels=y)
    return x, y


if __name__ == "__main__":
    main()
