"""The perception stack (``selfdisc_gym.wrappers``): pure numpy / OpenCV, no pybullet, no env import."""
