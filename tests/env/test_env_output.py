"""Importing and using the env prints nothing: pybullet's banner and connection line stay off stdout."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120, check=True
    )


def test_import_build_reset_step_close_print_nothing() -> None:
    done = _run(
        """
        print("before", flush=True)
        import gymnasium as gym
        import selfdisc_gym  # noqa: F401
        env = gym.make("SelfDiscover-v0")
        env.reset(seed=0)
        env.step(env.action_space.sample())
        second = gym.make("SelfDiscover-v0")  # a second connection prints nothing either
        second.reset(seed=1)
        second.close()
        env.close()
        print("after")
        """
    )
    assert done.stdout == "before\nafter\n"
    assert "pybullet build time" not in done.stderr and "argv[0]" not in done.stderr, done.stderr


def test_quiet_output_drops_only_what_is_written_inside_and_restores_the_descriptors() -> None:
    done = _run(
        """
        import os, sys
        from selfdisc_gym.world import quiet_output
        print("kept 1", flush=False)  # still in Python's buffer: flushed before the redirect
        with quiet_output((1, 2)):
            os.write(1, b"dropped stdout\\n")
            os.write(2, b"dropped stderr\\n")
            print("dropped print")
        os.write(1, b"kept 2\\n")
        os.write(2, b"kept stderr\\n")
        """
    )
    assert done.stdout == "kept 1\nkept 2\n"
    assert done.stderr == "kept stderr\n"
