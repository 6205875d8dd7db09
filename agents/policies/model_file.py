"""Reading a Stable-Baselines3 model zip without running anything stored in it.

Stable-Baselines3's own ``load`` unpickles (cloudpickle) every ``:serialized:`` entry of the zip's
``data`` JSON, so a shared model file could run any code it carries. `read_model_file` never does:

- ``data`` is read as plain JSON. The pickled entries a model needs are rebuilt instead of read: the
  observation and action spaces come from the env the policy will act in (`policies/learned.py`), the
  policy class from a short allowlist (`POLICY_CLASSES`), recognised from its pickled *reference*
  (a module and a class name) by reading the pickle's opcodes with `pickletools`, which executes nothing.
- The pickled entries that are training state or schedules (`IGNORED`) are dropped: a loaded policy
  does not need them and a resumed training gets them from its own settings.
- Any other pickled entry (`:serialized:`) is refused: the file needs unpickling, and it is not loaded.
- The weights (``*.pth``) are read with ``torch.load(..., weights_only=True)``: tensors only.

`build_model` makes a fresh PPO or SAC from the spaces and the file's plain ``policy_kwargs`` and
copies the weights in; `restore` copies a file's weights, torch variables and step count into an
existing model (``selfdisc train --resume-from``).
"""

from __future__ import annotations

import base64
import binascii
import importlib
import io
import json
import pickletools
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
from gymnasium import spaces

#: Pickled policy class references accepted -> the algorithm that trains them.
POLICY_CLASSES: dict[tuple[str, str], str] = {
    ("stable_baselines3.common.policies", "MultiInputActorCriticPolicy"): "ppo",
    ("stable_baselines3.common.policies", "ActorCriticPolicy"): "ppo",
    ("stable_baselines3.sac.policies", "MultiInputPolicy"): "sac",
    ("stable_baselines3.sac.policies", "SACPolicy"): "sac",
    ("selfdisc_gym.agents.policies.slot", "SlotPolicy"): "ppo",
}
#: Pickled entries rebuilt from the env and this allowlist, never read.
REBUILT = ("policy_class", "observation_space", "action_space")
#: Pickled entries of SB3's training state and schedules, dropped unread.
IGNORED = (
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
    "lr_schedule",
    "clip_range",
    "clip_range_vf",
    "learning_rate",
    "rollout_buffer_class",
    "replay_buffer_class",
    "train_freq",
    "action_noise",
)
#: The project's own record in ``data`` (written by ``training/train.py``).
META_KEY = "selfdisc"
#: Refuse members bigger than this (a model of this project is a few MB).
MAX_MEMBER_BYTES = 256 << 20
_REFERENCE_OPS = {"PROTO", "FRAME", "MEMOIZE", "BINPUT", "LONG_BINPUT", "STOP"}
_STRING_OPS = {"SHORT_BINUNICODE", "BINUNICODE", "UNICODE", "BINUNICODE8"}


def is_pickled(value: Any) -> bool:
    """Whether a ``data`` entry is one SB3 pickled (a dict with a ``:serialized:`` string)."""
    return isinstance(value, dict) and ":serialized:" in value


def class_reference(entry: Any, what: str) -> tuple[str, str]:
    """(module, name) of a pickled class reference, read from the opcodes (nothing is executed).

    Raises:
        ValueError: the pickle is anything but one global reference.
    """
    if not is_pickled(entry):
        raise ValueError(f"{what}: expected a pickled class reference, got {type(entry).__name__}")
    try:
        raw = base64.b64decode(entry[":serialized:"], validate=True)
        ops = list(pickletools.genops(raw))
    except (binascii.Error, ValueError, TypeError) as error:
        raise ValueError(f"{what}: not a readable pickle ({error})") from error
    strings: list[str] = []
    ref: tuple[str, str] | None = None
    for op, arg, _pos in ops:
        if op.name in _STRING_OPS:
            strings.append(str(arg))
        elif op.name == "STACK_GLOBAL" and ref is None and len(strings) == 2:
            ref = (strings[0], strings[1])
        elif op.name == "GLOBAL" and ref is None and not strings:
            module, _, name = str(arg).partition(" ")
            ref = (module, name)
        elif op.name not in _REFERENCE_OPS:
            raise ValueError(f"{what}: the pickle does more than name a class (opcode {op.name}); refusing it")
    if ref is None or ops[-1][0].name != "STOP":
        raise ValueError(f"{what}: the pickle names no class; refusing it")
    return ref


@dataclass(frozen=True)
class ModelFile:
    """What `read_model_file` read: plain JSON entries, the project's record, the weights."""

    path: Path
    #: the plain (JSON) entries of ``data``; the pickled ones are not here
    data: dict[str, Any]
    #: the project's own record (``data["selfdisc"]``), {} for a model saved by SB3 alone
    meta: dict[str, Any]
    #: (module, class name) of the policy class, a key of `POLICY_CLASSES`
    policy: tuple[str, str]
    #: torch state dicts by SB3's name ("policy", "policy.optimizer", ...)
    params: dict[str, Any] = field(repr=False)
    #: SB3's torch variables (SAC's ``log_ent_coef``)
    variables: dict[str, Any] = field(repr=False)

    @property
    def algo(self) -> str:
        """``"ppo"`` or ``"sac"``."""
        return POLICY_CLASSES[self.policy]

    def policy_class(self) -> Any:
        """The policy class (imported from the allowlist, not from the file)."""
        module, name = self.policy
        return getattr(importlib.import_module(module), name)


def _member(archive: zipfile.ZipFile, name: str, path: Path) -> bytes:
    info = archive.getinfo(name)
    if info.file_size > MAX_MEMBER_BYTES:
        raise ValueError(f"load_policy: {path}: {name} is {info.file_size} bytes, over {MAX_MEMBER_BYTES}")
    return archive.read(name)


def _tensors(raw: bytes, name: str, path: Path) -> Any:
    import torch

    try:
        return torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises UnpicklingError, RuntimeError, EOFError ... for a bad file
        raise ValueError(
            f"load_policy: {path}: {name} is not a file of tensors only ({type(error).__name__}: "
            f"{str(error).splitlines()[0] if str(error) else ''}); refusing it"
        ) from error


def read_model_file(path: str | Path) -> ModelFile:
    """The model zip at ``path``, read without unpickling anything (see the module's docstring).

    Raises:
        ValueError: no such file, not an SB3 zip, a pickled entry that is neither rebuilt nor ignored,
            a policy class off the allowlist, or weights that are not plain tensors.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"load_policy: no model file at {path}; expected a .zip written by `selfdisc train`")
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            if "data" not in names or "policy.pth" not in names:
                raise ValueError(f"load_policy: {path} is not a Stable-Baselines3 model zip (no data or policy.pth)")
            data = json.loads(_member(archive, "data", path))
            weights = {n: _member(archive, n, path) for n in names if n.endswith(".pth") and "/" not in n}
    except (zipfile.BadZipFile, OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"load_policy: {path} is not a Stable-Baselines3 model zip ({error})") from error
    if not isinstance(data, dict):
        raise ValueError(f"load_policy: {path}: its data must be a JSON object, got {type(data).__name__}")
    for key, value in data.items():
        if is_pickled(value) and key not in REBUILT + IGNORED:
            raise ValueError(
                f"load_policy: {path}: data entry {key!r} is a pickled object ({value.get(':type:', '?')}); "
                "loading it would run code from the file, so the file is refused "
                "(a model saved by `selfdisc train` has no such entry)"
            )
    ref = class_reference(data.get("policy_class"), f"load_policy: {path}: policy_class")
    if ref not in POLICY_CLASSES:
        raise ValueError(
            f"load_policy: {path}: policy class {'.'.join(ref)} is not one this project trains; expected one of "
            f"{sorted('.'.join(k) for k in POLICY_CLASSES)}"
        )
    meta = data.get(META_KEY) or {}
    if not isinstance(meta, dict):
        raise ValueError(f"load_policy: {path}: data entry {META_KEY!r} must be a JSON object, got {meta!r:.80}")
    plain = {k: v for k, v in data.items() if not is_pickled(v)}
    kwargs = plain.get("policy_kwargs", {})
    if not isinstance(kwargs, dict):
        raise ValueError(f"load_policy: {path}: policy_kwargs must be a JSON object, got {kwargs!r:.80}")
    variables = (
        _tensors(weights.pop("pytorch_variables.pth"), "pytorch_variables.pth", path)
        if ("pytorch_variables.pth" in weights)
        else {}
    )
    params = {name[: -len(".pth")]: _tensors(raw, name, path) for name, raw in weights.items()}
    if not isinstance(variables, dict) or not all(isinstance(v, dict) for v in params.values()):
        raise ValueError(f"load_policy: {path}: the weights must be state dicts of tensors")
    return ModelFile(path, plain, meta, ref, params, variables)


class _Spaces(gym.Env):
    """An env that only declares spaces: what SB3 needs to build a model for prediction."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        raise RuntimeError("a loaded policy's placeholder env cannot be reset")

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        raise RuntimeError("a loaded policy's placeholder env cannot step")


def policy_kwargs(file: ModelFile) -> dict[str, Any]:
    """The file's ``policy_kwargs`` as SB3's ``load`` reads them (no device; a net_arch list's dict unwrapped)."""
    kwargs = json.loads(json.dumps(file.data.get("policy_kwargs", {})))
    kwargs.pop("device", None)
    arch = kwargs.get("net_arch")
    if isinstance(arch, list) and arch and isinstance(arch[0], dict):
        kwargs["net_arch"] = arch[0]
    return kwargs


def build_model(file: ModelFile, observation_space: spaces.Space, action_space: spaces.Space) -> Any:
    """A fresh PPO or SAC on these spaces with the file's policy and weights (for prediction)."""
    from stable_baselines3 import PPO, SAC

    algo: Any = {"ppo": PPO, "sac": SAC}[file.algo]
    extra = {"buffer_size": 1} if file.algo == "sac" else {"n_steps": 2, "batch_size": 2}
    try:
        model = algo(
            file.policy_class(),
            _Spaces(observation_space, action_space),
            policy_kwargs=policy_kwargs(file),
            device="cpu",
            **extra,
        )
    except (TypeError, ValueError, AssertionError) as error:
        raise ValueError(f"load_policy: {file.path}: its policy_kwargs do not build the policy ({error})") from error
    restore(model, file)
    return model


def restore(model: Any, file: ModelFile) -> None:
    """Copy ``file``'s weights, torch variables and step count into ``model`` (same algorithm and spaces)."""
    from stable_baselines3.common.save_util import recursive_setattr

    try:
        model.set_parameters(file.params, exact_match=True, device="cpu")
    except (RuntimeError, ValueError, KeyError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(
            f"load_policy: {file.path}: its weights do not fit this env's spaces and policy ({first})"
        ) from error
    declared = set(model._get_torch_save_params()[1])
    for name, value in file.variables.items():
        if value is None:
            continue
        if name not in declared:
            raise ValueError(f"load_policy: {file.path}: unknown torch variable {name!r}; expected {sorted(declared)}")
        recursive_setattr(model, f"{name}.data", value.data)
    model.num_timesteps = int(file.data.get("num_timesteps", 0))
    for key in ("_episode_num", "_n_updates"):
        if isinstance(file.data.get(key), int):
            setattr(model, key, file.data[key])
