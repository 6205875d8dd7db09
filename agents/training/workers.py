"""Subprocess workers whose errors reach the learner with their own cause.

When an env raises inside a `SubprocVecEnv` worker (a bad scene, a refused config), the worker dies
and the learner sees only ``EOFError`` or ``ConnectionResetError`` from the closed pipe. Here each
worker writes its exception (type, message, the last frames of its traceback) to its own report file
before it dies; `ReportingSubprocVecEnv` turns a broken pipe into a `WorkerError` with that cause
(a ValueError when the worker's error was one, so ``selfdisc train`` shows it in one line).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import gymnasium as gym
from selfdisc_gym.agents.storage import write_text
from stable_baselines3.common.vec_env import SubprocVecEnv

#: What a dead worker's pipe raises in the learner.
_PIPE_ERRORS = (EOFError, ConnectionError, BrokenPipeError)


class WorkerError(RuntimeError):
    """A training worker failed; the message holds the worker's own exception."""


class WorkerValueError(WorkerError, ValueError):
    """A training worker refused a value (its ValueError)."""


def _report(path: str, error: BaseException) -> None:
    """Write the worker's exception to ``path`` and end the worker (the learner reads the report)."""
    frames = traceback.extract_tb(error.__traceback__)[-3:]
    where = "; ".join(f"{Path(f.filename).name}:{f.lineno} in {f.name}" for f in frames)
    text = f"{type(error).__name__}: {error}".replace("\n", " ")
    write_text(path, f"{text}\n{where}")
    os._exit(1)  # quietly: the learner raises the error with this cause


class _Reporting(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Report an exception of ``reset`` or ``step`` to ``path``, then let it end the worker."""

    def __init__(self, env: gym.Env, path: str) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, path=path)
        super().__init__(env)
        self._path = path

    def reset(self, **kwargs: Any) -> Any:
        try:
            return self.env.reset(**kwargs)
        except Exception as error:
            _report(self._path, error)
            raise  # not reached: _report ends the worker

    def step(self, action: Any) -> Any:
        try:
            return self.env.step(action)
        except Exception as error:
            _report(self._path, error)
            raise  # not reached: _report ends the worker


class _Build:
    """A worker's env factory that reports a failure to build the env (picklable)."""

    def __init__(self, make: Callable[[], gym.Env], path: str) -> None:
        self.make, self.path = make, path

    def __call__(self) -> gym.Env:
        try:
            env = self.make()
        except Exception as error:
            _report(self.path, error)
            raise  # not reached: _report ends the worker
        return _Reporting(env, self.path)


class ReportingSubprocVecEnv(SubprocVecEnv):
    """`SubprocVecEnv` (same arguments) that raises a `WorkerError` with the failed worker's own cause."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], start_method: str | None = None) -> None:
        self._reports = tempfile.mkdtemp(prefix="selfdisc-workers-")
        paths = [os.path.join(self._reports, f"worker{i}.txt") for i in range(len(env_fns))]
        try:
            super().__init__([_Build(fn, p) for fn, p in zip(env_fns, paths, strict=True)], start_method)
        except _PIPE_ERRORS as error:
            self._raise(error)

    def _raise(self, error: BaseException) -> NoReturn:
        for process in getattr(self, "processes", []):  # the others too: the run is over
            process.terminate()
        causes = []
        for path in sorted(Path(self._reports).glob("worker*.txt")):
            text, _, where = path.read_text(encoding="utf-8").partition("\n")
            kind, _, message = text.partition(": ")
            causes.append((path.stem, kind, message, where))
        shutil.rmtree(self._reports, ignore_errors=True)
        if not causes:
            raise WorkerError(
                "a training worker ended before it could report why (it may not have started: its env "
                f"factory must be importable in a subprocess); the pipe said {type(error).__name__}: {error}"
            ) from error
        name, kind, message, where = causes[0]
        cls = WorkerValueError if kind == "ValueError" else WorkerError
        raise cls(f"training {name} failed: {kind}: {message} (at {where})") from None

    def step_wait(self) -> Any:
        try:
            return super().step_wait()
        except _PIPE_ERRORS as error:
            self._raise(error)

    def reset(self) -> Any:
        try:
            return super().reset()
        except _PIPE_ERRORS as error:
            self._raise(error)

    def env_method(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().env_method(*args, **kwargs)
        except _PIPE_ERRORS as error:
            self._raise(error)

    def get_attr(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().get_attr(*args, **kwargs)
        except _PIPE_ERRORS as error:
            self._raise(error)

    def close(self) -> None:
        try:
            super().close()
        except _PIPE_ERRORS:
            pass
        finally:
            shutil.rmtree(self._reports, ignore_errors=True)
