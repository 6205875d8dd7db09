"""Agents, evaluation and the command line (``selfdisc_gym.agents``)."""
