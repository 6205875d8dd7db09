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

Every size is bounded before anything is allocated: the file is a regular file read through
``selfdisc_gym.files`` (at most `MAX_MODEL_BYTES`), the members read hold at most `MAX_MODEL_BYTES`
uncompressed all together (their declared sizes, checked before a byte is inflated; a weights file's
own archive too), ``data`` nests at most 64 deep, and the network ``policy_kwargs`` describes has at
most `MAX_PARAMETERS` parameters (counted from its layer widths before it is built). The numbers read
are checked too: every number in ``data`` finite, the step counters integers in ``0..MAX_TIMESTEPS``,
the project's record (`META_KEY`) of the expected types with no pickled entry inside it. Every refusal
is one ValueError line naming the file and the field.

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
import math
import pickletools
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
from gymnasium import spaces

from selfdisc_gym.files import loads_json, read_bytes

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
#: Most bytes of a model zip: the file, and its members read (uncompressed, all together); ours hold 1.3 MB.
MAX_MODEL_BYTES = 64 << 20
#: Most parameters the network of a file's ``policy_kwargs`` may have (the shipped policies: about 100,000).
MAX_PARAMETERS = 4_000_000
#: Largest step counter a model file may hold (``selfdisc train --timesteps`` is at most 10^10).
MAX_TIMESTEPS = 10**10
#: SB3's step counters in ``data``: integers in 0..MAX_TIMESTEPS when present.
COUNTERS = ("num_timesteps", "_total_timesteps", "_num_timesteps_at_start", "_episode_num", "_n_updates")
#: The layer-width lists ``net_arch`` may hold, by head (a plain list: every head).
HEADS = ("pi", "vf", "qf")
#: Largest ``n_critics`` of a SAC policy.
MAX_CRITICS = 10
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


def _where(path: Path) -> str:
    return f"load_policy: {path}"


def _members(archive: zipfile.ZipFile, names: list[str], path: Path) -> dict[str, bytes]:
    """The members ``names`` of ``archive``, their declared sizes checked (all together at most
    `MAX_MODEL_BYTES`) before any is read; encrypted members and unknown compressions refused."""
    infos = [archive.getinfo(n) for n in names]
    total = sum(info.file_size for info in infos)
    if total > MAX_MODEL_BYTES:
        raise ValueError(
            f"{_where(path)}: its members {names} declare {total} bytes uncompressed, at most {MAX_MODEL_BYTES}"
        )
    out = {}
    for info in infos:
        if info.flag_bits & 0x1:
            raise ValueError(f"{_where(path)}: {info.filename} is encrypted; a model file is not")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise ValueError(
                f"{_where(path)}: {info.filename} uses compression method {info.compress_type}; "
                "expected stored or deflated"
            )
        out[info.filename] = archive.read(info)
    return out


def _tensors(raw: bytes, name: str, path: Path) -> Any:
    import torch

    try:  # torch's own format is a zip of stored records: its declared sizes bound what torch allocates
        with zipfile.ZipFile(io.BytesIO(raw)) as inner:
            records = inner.infolist()
    except zipfile.BadZipFile:
        raise ValueError(f"{_where(path)}: {name} is not a file of tensors saved by torch; refusing it") from None
    declared = sum(r.file_size for r in records)
    if declared > MAX_MODEL_BYTES or any(r.compress_type != zipfile.ZIP_STORED for r in records):
        raise ValueError(
            f"{_where(path)}: {name} declares {declared} bytes of compressed or oversized records; refusing it"
        )
    try:
        return torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises UnpicklingError, RuntimeError, EOFError ... for a bad file
        raise ValueError(
            f"{_where(path)}: {name} is not a file of tensors only ({type(error).__name__}: "
            f"{str(error).splitlines()[0] if str(error) else ''}); refusing it"
        ) from error


def _pickled_inside(value: Any, where: str) -> str | None:
    """The dotted name of the first pickled entry (``:serialized:``) nested in ``value``, else None."""
    stack = [(where, value)]
    while stack:
        name, item = stack.pop()
        if is_pickled(item):
            return name
        if isinstance(item, dict):
            stack.extend((f"{name}.{k}", v) for k, v in item.items())
        elif isinstance(item, list):
            stack.extend((f"{name}[{i}]", v) for i, v in enumerate(item))
    return None


def _non_finite(value: Any, where: str) -> str | None:
    """The dotted name of the first NaN or infinite number in ``value``, else None."""
    stack = [(where, value)]
    while stack:
        name, item = stack.pop()
        if isinstance(item, float) and not math.isfinite(item):
            return name
        if isinstance(item, dict):
            stack.extend((f"{name}.{k}", v) for k, v in item.items())
        elif isinstance(item, list):
            stack.extend((f"{name}[{i}]", v) for i, v in enumerate(item))
    return None


def _check_data(data: dict[str, Any], path: Path) -> None:
    """The checks of ``data``'s plain entries that need no env (see the module's docstring)."""
    for key, value in data.items():
        if is_pickled(value):
            if key not in REBUILT + IGNORED:
                raise ValueError(
                    f"{_where(path)}: data entry {key!r} is a pickled object ({value.get(':type:', '?')!s:.80}); "
                    "loading it would run code from the file, so the file is refused "
                    "(a model saved by `selfdisc train` has no such entry)"
                )
            continue
        inner = _pickled_inside(value, key)
        if inner is not None:
            raise ValueError(
                f"{_where(path)}: data entry {inner!r} is a pickled object; loading it would run code from the "
                "file, so the file is refused (a model saved by `selfdisc train` has none)"
            )
        bad = _non_finite(value, key)
        if bad is not None:
            raise ValueError(f"{_where(path)}: data entry {bad!r} must be a finite number, got a NaN or infinity")
    for key in COUNTERS:
        value = data.get(key, 0)
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_TIMESTEPS:
            raise ValueError(
                f"{_where(path)}: {key} must be an integer in 0..{MAX_TIMESTEPS} (a step count), got {value!r:.80}"
            )
    meta = data.get(META_KEY) or {}
    if not isinstance(meta, dict):
        raise ValueError(f"{_where(path)}: data entry {META_KEY!r} must be a JSON object, got {meta!r:.80}")
    kinds = {
        "action": (str,),
        "action_repeat": (int,),
        "hand": (dict, type(None)),
        "reach": (dict, type(None)),
        "command": (str,),
        "settings": (dict,),
        "observation_keys": (list,),
    }
    for key, types in kinds.items():
        if key in meta and (isinstance(meta[key], bool) or not isinstance(meta[key], types)):
            names = {str: "text", int: "an integer", dict: "an object", list: "a list", type(None): "null"}
            expected = " or ".join(names[t] for t in types)
            raise ValueError(f"{_where(path)}: {META_KEY}.{key} must be {expected}, got {meta[key]!r:.80}")
    kwargs = data.get("policy_kwargs", {})
    if not isinstance(kwargs, dict):
        raise ValueError(f"{_where(path)}: policy_kwargs must be a JSON object, got {kwargs!r:.80}")


def read_model_file(path: str | Path) -> ModelFile:
    """The model zip at ``path``, read without unpickling anything (see the module's docstring).

    Raises:
        ValueError: no such file, not an SB3 zip, over a size limit, a pickled entry that is neither
            rebuilt nor ignored (at any depth), a number out of range, a policy class off the
            allowlist, or weights that are not plain tensors; one line naming the file and the field.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"load_policy: no model file at {path}; expected a .zip written by `selfdisc train`")
    raw = read_bytes(path, MAX_MODEL_BYTES, _where(path))
    try:
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            names = archive.namelist()
            if "data" not in names or "policy.pth" not in names:
                raise ValueError(f"load_policy: {path} is not a Stable-Baselines3 model zip (no data or policy.pth)")
            wanted = ["data", *sorted({n for n in names if n.endswith(".pth") and "/" not in n})]
            members = _members(archive, wanted, path)
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error, RuntimeError, NotImplementedError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(f"load_policy: {path} is not a Stable-Baselines3 model zip ({first})") from error
    del raw
    data = loads_json(members.pop("data"), f"{_where(path)}: data", allow_nan=True)
    if not isinstance(data, dict):
        raise ValueError(f"load_policy: {path}: its data must be a JSON object, got {type(data).__name__}")
    _check_data(data, path)
    ref = class_reference(data.get("policy_class"), f"load_policy: {path}: policy_class")
    if ref not in POLICY_CLASSES:
        raise ValueError(
            f"load_policy: {path}: policy class {'.'.join(ref)} is not one this project trains; expected one of "
            f"{sorted('.'.join(k) for k in POLICY_CLASSES)}"
        )
    meta = data.get(META_KEY) or {}
    plain = {k: v for k, v in data.items() if not is_pickled(v)}
    variables = (
        _tensors(members.pop("pytorch_variables.pth"), "pytorch_variables.pth", path)
        if ("pytorch_variables.pth" in members)
        else {}
    )
    params = {name[: -len(".pth")]: _tensors(members.pop(name), name, path) for name in list(members)}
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


def _widths(value: Any, where: str) -> list[int]:
    if not isinstance(value, list) or not all(isinstance(w, int) and not isinstance(w, bool) for w in value):
        raise ValueError(f"{where} must be a list of layer widths (integers), got {value!r:.80}")
    if any(w < 1 for w in value):
        raise ValueError(f"{where}: layer widths must be >= 1, got {value!r:.80}")
    return value


def parameter_count(kwargs: dict[str, Any], observation_space: spaces.Space, action_space: spaces.Space) -> int:
    """How many parameters the policy of ``kwargs`` (`policy_kwargs`) has on these spaces, from its layer
    widths alone (nothing is built): every head's MLP from the flattened observation to the action,
    SAC's critics counted ``n_critics`` times, any other width (``hidden``, an extractor's dimension)
    as one more layer on the observation.

    Raises:
        ValueError: ``net_arch`` is not a list of widths >= 1 (or a dict of them by head), or
            ``n_critics`` is not an integer in 1..`MAX_CRITICS`.
    """
    n_in = int(spaces.flatdim(observation_space))
    n_out = int(spaces.flatdim(action_space))
    arch = kwargs.get("net_arch", [64, 64])
    if arch is None:
        arch = [64, 64]
    if isinstance(arch, dict):
        unknown = sorted(set(arch) - set(HEADS))
        if unknown:
            raise ValueError(f"policy_kwargs.net_arch: unknown heads {unknown}; expected some of {list(HEADS)}")
        heads = {h: _widths(v, f"policy_kwargs.net_arch.{h}") for h, v in arch.items()}
    else:
        widths = _widths(arch, "policy_kwargs.net_arch")
        heads = {h: widths for h in HEADS}
    critics = kwargs.get("n_critics", 2)
    if isinstance(critics, bool) or not isinstance(critics, int) or not 1 <= critics <= MAX_CRITICS:
        raise ValueError(f"policy_kwargs.n_critics must be an integer in 1..{MAX_CRITICS}, got {critics!r:.80}")
    total = 0
    for head, widths in heads.items():
        dims = [n_in + (n_out if head == "qf" else 0), *widths, n_out]
        total += sum((a + 1) * b for a, b in zip(dims, dims[1:], strict=False)) * (critics if head == "qf" else 1)
    stack = [v for k, v in kwargs.items() if k not in ("net_arch", "n_critics")]
    while stack:  # any other integer may be a width: a layer of that many units on the observation
        item = stack.pop()
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, int) and not isinstance(item, bool) and item > 0:
            total += (n_in + 1) * item
    return total


def build_model(file: ModelFile, observation_space: spaces.Space, action_space: spaces.Space) -> Any:
    """A fresh PPO or SAC on these spaces with the file's policy and weights (for prediction).

    Raises:
        ValueError: the file's ``policy_kwargs`` describe a network of more than `MAX_PARAMETERS`
            parameters (refused before it is built) or one that cannot be built on these spaces.
    """
    from stable_baselines3 import PPO, SAC

    kwargs = policy_kwargs(file)
    try:
        count = parameter_count(kwargs, observation_space, action_space)
    except ValueError as error:
        raise ValueError(f"load_policy: {file.path}: {error}") from None
    if count > MAX_PARAMETERS:
        raise ValueError(
            f"load_policy: {file.path}: policy_kwargs describe a network of about {count} parameters, "
            f"at most {MAX_PARAMETERS} (net_arch {kwargs.get('net_arch')!r:.80})"
        )
    algo: Any = {"ppo": PPO, "sac": SAC}[file.algo]
    extra = {"buffer_size": 1} if file.algo == "sac" else {"n_steps": 2, "batch_size": 2}
    try:
        model = algo(
            file.policy_class(),
            _Spaces(observation_space, action_space),
            policy_kwargs=kwargs,
            device="cpu",
            **extra,
        )
    except (TypeError, ValueError, AssertionError, RuntimeError, KeyError, IndexError, AttributeError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(f"load_policy: {file.path}: its policy_kwargs do not build the policy ({first})") from error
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
