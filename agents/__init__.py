"""Agents of selfdisc-gym (``selfdisc_gym.agents``), one sub-package per role.

- ``policies``: what moves the arm: the naive motion, random actions, the controllers (reach options,
  held joint actions, hand targets) and a learned policy loaded from a saved model (``make_policy``).
- ``training``: ``selfdisc train`` (Stable-Baselines3 on the perception's intrinsic reward).
- ``evaluation``: ``selfdisc eval`` (scored episodes, results.json, the report).
- ``pictures``: figures, overlays, videos and the demo.
- ``cli``: the ``selfdisc`` command line.
- ``models``: the shipped model files (package data).

Dependencies point one way: cli -> training / evaluation / pictures -> policies -> the perception
wrapper (``selfdisc_gym.wrappers``) and the environment. Training reuses evaluation's scoring and
pictures draw evaluation's records; evaluation imports neither, and loads a policy without training.
"""
