"""``python -m selfdisc_gym`` is the ``selfdisc`` command line."""

from selfdisc_gym.agents.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
