"""What a push of a slot will do, learned from the perception's own reading of its contacts (never ground truth).

A push of slot i has one of three outcomes, as the perception itself reads them (`label_push`):

* **displaced**: the protoobject's P(usable) has passed 0.5 by the next decision (the interaction check
  read it displaced after the contact, Eq. 5 raised it);
* **stayed**: its P(usable) has fallen to ``stayed_below`` or under (the check read it stayed where the
  arm reached it: a fixed object, a print);
* **no reading**: neither (the push missed, the protoobject left memory, the check could not tell).

`OutcomeModel` predicts them from the slot's features (`slot_features.FEATURES`, the columns
``INPUTS``) with two heads, each a small ensemble of logistic regressions (`LogisticEnsemble`):
P(read) = P(a reading at all) and P(displaced | read). Each member is fitted by Newton's method on the
L2-regularised log-likelihood, pulled towards its prior weights ``w0`` (zero for a fresh model):

    maximise  sum_n c_n [y_n log s(w.x_n) + (1 - y_n) log(1 - s(w.x_n))] - l2 / 2 |w - w0|^2

with per-member sample counts c_n drawn from Poisson(1) (online bagging: the members see different
resamples of the same data, so their spread measures what the data do not pin down, the ensemble's
*disagreement*). Online, `OutcomeModel.observe` adds an episode's labelled pushes and refits each member
from the loaded weights as prior: the model the policy starts an episode with is the one fitted offline
(``scripts/fit_push_outcome.py``) on proc-train's labels, and it adapts to the scene as it pushes.

Saved as JSON (`save`), read back with every array checked (`load`: the keys, the input names, shapes,
dtype float64, finite values); nothing is unpickled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from selfdisc_gym.agents.policies.slot_features import COLUMN
from selfdisc_gym.agents.storage import write_json

from selfdisc_gym.files import loads_json, read_bytes

#: the slot features (`slot_features.FEATURES`) the model reads, in order
INPUTS = (
    "height",
    "saliency",
    "saliency_rank",
    "attention_rank",
    "contrast",
    "fill",
    "squareness",
    "neighbours",
    "hand_distance",
    "pushed",
    "unseen",
    "area",
    "p_self",
)
#: the outcomes `label_push` gives
DISPLACED, STAYED, NO_READING = 1, 0, -1
#: the file format's name and version
FORMAT = "selfdisc-push-outcome"
VERSION = 1
#: a model file is at most this large
MAX_BYTES = 1 << 20


def inputs_of(features: np.ndarray) -> np.ndarray:
    """(n, len(INPUTS)) the model's inputs from (n, F) `slot_features` rows."""
    rows = np.atleast_2d(np.asarray(features, dtype=np.float64))
    return rows[:, [COLUMN[name] for name in INPUTS]]


def label_push(p_usable_after: float | None, prior: float, stayed_below: float) -> int:
    """The perception's reading of a push: DISPLACED when the pushed protoobject's P(usable) passed 0.5,
    STAYED when it fell to ``stayed_below`` or under (< ``prior``), NO_READING otherwise (or None: the
    protoobject is no longer in memory)."""
    if not stayed_below < prior:
        raise ValueError(f"label_push: stayed_below ({stayed_below}) must be below the prior ({prior})")
    if p_usable_after is None:
        return NO_READING
    if p_usable_after > 0.5:
        return DISPLACED
    if p_usable_after <= stayed_below:
        return STAYED
    return NO_READING


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def _design(x: np.ndarray) -> np.ndarray:
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    return np.hstack([x, np.ones((x.shape[0], 1))])


class LogisticEnsemble:
    """M logistic regressions over D inputs (weights (M, D + 1), the last column the bias), each fitted
    to its own Poisson(1) resample of the data around its prior weights (module docstring)."""

    def __init__(self, weights: np.ndarray, l2: float = 1.0) -> None:
        w = np.asarray(weights, dtype=np.float64)
        if w.ndim != 2 or w.shape[1] < 1 or w.shape[0] < 1:
            raise ValueError(f"LogisticEnsemble: weights must be (members, inputs + 1), got shape {w.shape}")
        if not np.isfinite(w).all():
            raise ValueError("LogisticEnsemble: weights must be finite")
        if not (math.isfinite(l2) and l2 > 0):
            raise ValueError(f"LogisticEnsemble: l2 must be a finite number > 0, got {l2!r}")
        self.prior = w.copy()
        self.weights = w.copy()
        self.l2 = float(l2)

    @classmethod
    def fresh(cls, members: int, n_inputs: int, l2: float = 1.0) -> LogisticEnsemble:
        if members < 1 or n_inputs < 0:
            raise ValueError(f"LogisticEnsemble: members >= 1 and inputs >= 0, got {members}, {n_inputs}")
        return cls(np.zeros((members, n_inputs + 1)), l2)

    @property
    def members(self) -> int:
        return int(self.weights.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.weights.shape[1] - 1)

    def predict_members(self, x: np.ndarray) -> np.ndarray:
        """(M, n) each member's probability for the (n, D) inputs."""
        design = _design(x)
        if design.shape[1] != self.weights.shape[1]:
            raise ValueError(f"LogisticEnsemble: inputs must have {self.n_inputs} columns, got {design.shape[1] - 1}")
        return _sigmoid(self.weights @ design.T)

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n,) the members' mean probability and (n,) their standard deviation (the disagreement)."""
        p = self.predict_members(x)
        return p.mean(axis=0), p.std(axis=0)

    def fit(self, x: np.ndarray, y: np.ndarray, rng: np.random.Generator, iterations: int = 20) -> None:
        """Refit every member from its prior weights to the (n, D) inputs and (n,) 0/1 labels, each with
        its own Poisson(1) counts (``rng``); a few Newton steps of the module docstring's objective."""
        design = _design(x)
        y = np.asarray(y, dtype=np.float64).reshape(-1)
        if design.shape[0] != y.shape[0]:
            raise ValueError(f"LogisticEnsemble.fit: {design.shape[0]} inputs but {y.shape[0]} labels")
        if design.shape[1] != self.weights.shape[1]:
            raise ValueError(f"LogisticEnsemble.fit: inputs must have {self.n_inputs} columns")
        if not np.isin(y, (0.0, 1.0)).all():
            raise ValueError("LogisticEnsemble.fit: labels must be 0 or 1")
        eye = np.eye(design.shape[1])
        for m in range(self.members):
            c = rng.poisson(1.0, size=y.shape[0]).astype(np.float64)
            w0 = self.prior[m]
            w = w0.copy()
            for _ in range(iterations):
                p = _sigmoid(design @ w)
                grad = design.T @ (c * (y - p)) - self.l2 * (w - w0)
                hess = (design * (c * p * (1 - p))[:, None]).T @ design + self.l2 * eye
                step = np.linalg.solve(hess, grad)
                w = w + step
                if float(np.abs(step).max()) < 1e-8:
                    break
            self.weights[m] = w

    def settle(self) -> None:
        """Make the fitted weights the prior of later fits (the offline model becomes the online one's start)."""
        self.prior = self.weights.copy()


class OutcomeModel:
    """The two heads of the module docstring: P(read) and P(displaced | read), over ``INPUTS``."""

    def __init__(self, read: LogisticEnsemble, displace: LogisticEnsemble, seed: int | None = 0) -> None:
        for name, head in (("read", read), ("displace", displace)):
            if head.n_inputs != len(INPUTS):
                raise ValueError(f"OutcomeModel: the {name} head must read {len(INPUTS)} inputs, got {head.n_inputs}")
        self.read = read
        self.displace = displace
        self.rng = np.random.default_rng(seed)
        self._x: list[np.ndarray] = []
        self._y: list[int] = []

    @classmethod
    def fresh(cls, members: int = 5, l2: float = 1.0, seed: int | None = 0) -> OutcomeModel:
        return cls(
            LogisticEnsemble.fresh(members, len(INPUTS), l2), LogisticEnsemble.fresh(members, len(INPUTS), l2), seed
        )

    def reset(self, seed: int | None = None) -> None:
        """A new episode: forget its observations, back to the prior weights; reseed when ``seed`` is given."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._x, self._y = [], []
        for head in (self.read, self.displace):
            head.weights = head.prior.copy()

    def predict(self, features: np.ndarray) -> dict[str, np.ndarray]:
        """Per (n, F) `slot_features` row: ``p_read``, ``p_displaced`` (given a reading), and each head's
        ensemble spread ``read_sd``, ``displaced_sd``."""
        x = inputs_of(features)
        p_read, read_sd = self.read.predict(x)
        p_disp, disp_sd = self.displace.predict(x)
        return {"p_read": p_read, "p_displaced": p_disp, "read_sd": read_sd, "displaced_sd": disp_sd}

    def fit(self, features: np.ndarray, labels: Sequence[int]) -> None:
        """Fit both heads to (n, F) feature rows and their `label_push` outcomes, from the prior weights."""
        x = inputs_of(features)
        y = np.asarray(labels, dtype=np.int64).reshape(-1)
        if x.shape[0] != y.shape[0]:
            raise ValueError(f"OutcomeModel.fit: {x.shape[0]} feature rows but {y.shape[0]} labels")
        if not np.isin(y, (DISPLACED, STAYED, NO_READING)).all():
            raise ValueError(f"OutcomeModel.fit: labels must be {DISPLACED}, {STAYED} or {NO_READING}")
        if len(y):
            self.read.fit(x, (y != NO_READING).astype(float), self.rng)
        read = y != NO_READING
        if read.any():
            self.displace.fit(x[read], (y[read] == DISPLACED).astype(float), self.rng)

    def observe(self, features: np.ndarray, label: int) -> None:
        """One labelled push of this episode (its slot's feature row when it was chosen): refit on all of
        the episode's pushes from the prior weights."""
        self._x.append(np.asarray(features, dtype=np.float64).reshape(-1))
        self._y.append(int(label))
        self.fit(np.stack(self._x), self._y)

    # -- as data -----------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "inputs": list(INPUTS),
            "l2": self.read.l2,
            "read": self.read.prior.tolist(),
            "displace": self.displace.prior.tolist(),
        }

    def save(self, path: str | Path) -> None:
        """The prior weights of both heads (and the inputs' names) as JSON, atomically."""
        write_json(path, self.to_json())

    @classmethod
    def from_json(cls, data: Any, label: str = "push-outcome model", seed: int | None = 0) -> OutcomeModel:
        """The model of `to_json`'s ``data``, every field checked (one ValueError naming it)."""
        if not isinstance(data, dict):
            raise ValueError(f"{label}: expected a JSON object, got {type(data).__name__}")
        want = {"format", "version", "inputs", "l2", "read", "displace"}
        if set(data) != want:
            raise ValueError(f"{label}: expected the keys {sorted(want)}, got {sorted(data)}")
        if data["format"] != FORMAT or data["version"] != VERSION:
            raise ValueError(
                f"{label}: format must be {FORMAT!r} version {VERSION}, got {data['format']!r} version {data['version']!r}"
            )
        if data["inputs"] != list(INPUTS):
            raise ValueError(f"{label}: inputs must be {list(INPUTS)}, got {data['inputs']!r}")
        l2 = data["l2"]
        if isinstance(l2, bool) or not isinstance(l2, (int, float)) or not (math.isfinite(l2) and l2 > 0):
            raise ValueError(f"{label}: l2 must be a finite number > 0, got {l2!r}")
        heads = []
        for name in ("read", "displace"):
            rows = data[name]
            if not isinstance(rows, list) or not all(
                isinstance(r, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in r)
                for r in rows
            ):
                raise ValueError(f"{label}: {name} must be a list of lists of numbers")
            try:
                w = np.array(data[name], dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{label}: {name} must be a (members, {len(INPUTS) + 1}) array of numbers") from None
            if w.ndim != 2 or w.shape[0] < 1 or w.shape[1] != len(INPUTS) + 1:
                raise ValueError(f"{label}: {name} must have shape (members, {len(INPUTS) + 1}), got {w.shape}")
            if not np.isfinite(w).all():
                raise ValueError(f"{label}: {name} must be finite")
            heads.append(LogisticEnsemble(w, float(l2)))
        return cls(heads[0], heads[1], seed)

    @classmethod
    def load(cls, path: str | Path, seed: int | None = 0) -> OutcomeModel:
        """The model saved at ``path`` (`save`), read as bounded JSON and checked (`from_json`)."""
        label = f"push-outcome model {path}"
        return cls.from_json(loads_json(read_bytes(path, MAX_BYTES, label), label), label, seed)
