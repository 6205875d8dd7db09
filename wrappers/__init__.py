"""The perception stack (``selfdisc_gym.wrappers``): pure numpy / OpenCV, no pybullet, no env import.

``SelfPerception`` wraps any Gymnasium env with a camera image and proprioception; each layer of the
paper's hierarchical model is one module with its own frozen parameter dataclass, gathered in
``PerceptionConfig``.
"""

from .attention import Attention, AttentionConfig
from .cusum import ArmMotionFilter, CusumDetector, MotionConfig
from .perception import PerceptionConfig, PerceptionStack
from .protoobject import ProtoobjectConfig
from .reward import IntrinsicReward, RewardConfig
from .touch import TouchConfig, touch_probability
from .usability import TABLE_II, UsabilityConfig
from .visual_field import TopDownConfig, VisualField, VisualFieldConfig
from .wrapper import DEFAULT_SENSORS, SelfPerception

__all__ = [
    "DEFAULT_SENSORS",
    "TABLE_II",
    "ArmMotionFilter",
    "Attention",
    "AttentionConfig",
    "CusumDetector",
    "IntrinsicReward",
    "MotionConfig",
    "PerceptionConfig",
    "PerceptionStack",
    "ProtoobjectConfig",
    "RewardConfig",
    "SelfPerception",
    "TopDownConfig",
    "TouchConfig",
    "UsabilityConfig",
    "VisualField",
    "VisualFieldConfig",
    "touch_probability",
]
