"""A slot-symmetric actor for the reach options: one scorer shared by the working memory's slots.

The reach options (`policies/reach.py`) are "push the protoobject in slot i" for the K slots of the
attention's working memory, and one sweep. Which slot holds which protoobject is an accident of
attention order, so a good choice must not depend on the slot's index but on what the slot holds:
its place in the image, its size, and the perception's beliefs P(self), P(usable), P(moving). A flat
MLP over the (K, 8) object table has to learn that K times over; trained briefly it learns which index
pays on average (the first policies of `docs/TRAINING.md` chose slot 0 at nearly every decision).

`SlotPolicy` builds the choice in the structure of the problem (permutation-equivariant, as in Deep
Sets, Zaheer et al. 2017):

    c     = tanh(W_c g)                                  g: everything but the object table, flattened
    l_i   = f([x_i, c]) + (v_i - 1) * EMPTY_PENALTY      x_i: slot i's row, v_i its valid flag; f shared
    l_K   = f_sweep([c, mean_i e_i])                      e_i: f's hidden layer for slot i
    pi    = softmax(l_0 ... l_K)

so that whatever the scorer learns about one slot holds for all, and an empty slot (a wasted decision
in `ReachOptions`) is all but excluded by construction. The value function is the usual MLP over all
inputs. Everything else is Stable-Baselines3's PPO (`ActorCriticPolicy`): ``selfdisc train --policy-net
slot`` passes this class instead of ``"MultiInputPolicy"`` (the default; the two are compared in
``docs/TRAINING.md``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

#: Logit taken off an empty slot's option (e^-20: never chosen, still differentiable).
EMPTY_PENALTY = 20.0
#: The observation key of the object table (rows ``[valid, cx, cy, w, h, p_self, p_usable, p_moving]``).
OBJECTS = "objects"
#: Observation keys of shape (K,) read as one more column of the slots' rows when present (the ``pushed`` of policies/controllers.py).
SLOT_COLUMNS = ("pushed",)


def _check_space(observation_space: gym.Space, action_space: gym.Space | None = None) -> tuple[int, int]:
    """(K, row length) of the object table; raises ValueError when the spaces do not fit the policy."""
    if not isinstance(observation_space, spaces.Dict) or OBJECTS not in observation_space.spaces:
        raise ValueError(
            f"SlotPolicy: the observation must be a Dict with an {OBJECTS!r} table (K, F); got {observation_space}"
        )
    shape = observation_space.spaces[OBJECTS].shape
    if shape is None or len(shape) != 2:
        raise ValueError(f"SlotPolicy: {OBJECTS!r} must have shape (K, F), got {shape}")
    k, f = int(shape[0]), int(shape[1])
    if action_space is not None and not (isinstance(action_space, spaces.Discrete) and int(action_space.n) == k + 1):
        raise ValueError(
            f"SlotPolicy: the action must be Discrete({k + 1}) (K slots and the sweep), got {action_space}"
        )
    return k, f


class SlotExtractor(BaseFeaturesExtractor):
    """Flatten the Dict observation slots first: ``[slot rows (K x (F + columns)), the rest (sorted keys)]``,
    where a slot's row is its object-table row followed by its entry of each `SLOT_COLUMNS` key present."""

    def __init__(self, observation_space: spaces.Dict) -> None:
        k, f = _check_space(observation_space)
        sub = observation_space.spaces
        self.columns = tuple(key for key in SLOT_COLUMNS if key in sub)
        for key in self.columns:
            if sub[key].shape != (k,):
                raise ValueError(
                    f"SlotPolicy: {key!r} must have shape ({k},), one entry per slot, got {sub[key].shape}"
                )
        self.rest_keys = tuple(sorted(key for key in sub if key != OBJECTS and key not in self.columns))
        rest = sum(int(np.prod(sub[key].shape or ())) for key in self.rest_keys)
        row = f + len(self.columns)
        super().__init__(observation_space, features_dim=k * row + rest)
        self.n_slots, self.slot_dim, self.context_dim = k, row, rest

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        rows = torch.cat([observations[OBJECTS]] + [observations[key].unsqueeze(-1) for key in self.columns], dim=2)
        parts = [rows.flatten(1)] + [observations[key].flatten(1) for key in self.rest_keys]
        return torch.cat(parts, dim=1)


class SlotScorer(nn.Module):
    """SB3's ``mlp_extractor`` for `SlotPolicy`: ``forward_actor`` gives the K + 1 option logits."""

    def __init__(
        self, n_slots: int, slot_dim: int, context_dim: int, hidden: int = 64, value_arch: tuple[int, ...] = (128, 128)
    ) -> None:
        super().__init__()
        self.n_slots, self.slot_dim = n_slots, slot_dim
        self.context = nn.Sequential(nn.Linear(context_dim, hidden), nn.Tanh()) if context_dim else None
        c = hidden if context_dim else 0
        self.slot_hidden = nn.Sequential(
            nn.Linear(slot_dim + c, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh()
        )
        self.slot_score = nn.Linear(hidden, 1)
        self.sweep_score = nn.Sequential(nn.Linear(c + hidden, hidden), nn.Tanh(), nn.Linear(hidden, 1))
        layers: list[nn.Module] = []
        width = n_slots * slot_dim + context_dim
        for size in value_arch:
            layers += [nn.Linear(width, size), nn.Tanh()]
            width = size
        self.value = nn.Sequential(*layers)
        self.latent_dim_pi = n_slots + 1
        self.latent_dim_vf = width

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        k, f = self.n_slots, self.slot_dim
        slots = features[:, : k * f].reshape(-1, k, f)
        rest = features[:, k * f :]
        if self.context is not None:
            ctx = self.context(rest)
            inputs = torch.cat([slots, ctx.unsqueeze(1).expand(-1, k, -1)], dim=2)
        else:
            ctx, inputs = rest[:, :0], slots
        hidden = self.slot_hidden(inputs)  # (B, K, hidden), one scorer for every slot
        logits = self.slot_score(hidden).squeeze(-1) + (slots[..., 0] - 1.0) * EMPTY_PENALTY
        sweep = self.sweep_score(torch.cat([ctx, hidden.mean(dim=1)], dim=1))
        return torch.cat([logits, sweep], dim=1)

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.value(features)


class SlotPolicy(MultiInputActorCriticPolicy):
    """PPO's actor-critic with `SlotScorer` as actor (see the module docstring).

    Args (besides SB3's): ``hidden`` the scorer's width; ``net_arch`` may give ``{"vf": [...]}`` for the
    value MLP (its ``pi`` entry is not used: the actor is the scorer).
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        lr_schedule: Any,
        hidden: int = 64,
        **kwargs: Any,
    ) -> None:
        _check_space(observation_space, action_space)
        self.hidden = int(hidden)
        kwargs.setdefault("features_extractor_class", SlotExtractor)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        arch = (
            self.net_arch.get("vf", [128, 128])
            if isinstance(self.net_arch, dict)
            else list(self.net_arch or [128, 128])
        )
        ext = self.features_extractor
        if not isinstance(ext, SlotExtractor):
            raise ValueError(f"SlotPolicy needs SlotExtractor features, got {type(ext).__name__}")
        # SB3 types mlp_extractor as its MlpExtractor; SlotScorer has the same interface
        self.mlp_extractor = SlotScorer(  # type: ignore[assignment]
            ext.n_slots, ext.slot_dim, ext.context_dim, self.hidden, tuple(arch)
        )

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        # the scorer's logits are the action's logits: no extra linear layer on top
        self.action_net = nn.Identity()
        if self.ortho_init:  # small initial logits (a near-uniform first policy), as SB3 does for its action_net
            scorer = self.mlp_extractor
            assert isinstance(scorer, SlotScorer)
            last = scorer.sweep_score[-1]
            assert isinstance(last, nn.Linear)
            for layer in (scorer.slot_score, last):
                nn.init.orthogonal_(layer.weight, gain=0.01)
                nn.init.zeros_(layer.bias)
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]  # SB3 passes lr to its optimizer class
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["hidden"] = self.hidden
        return data
