"""The perception stack (``selfdisc_gym.wrappers``): numpy, OpenCV and compiled numba kernels (``jit.py``),
no pybullet, no env import.

``SelfPerception`` wraps any Gymnasium env with a camera image and proprioception; each layer of the
paper's hierarchical model is one module with its own frozen parameter dataclass, gathered in
``PerceptionConfig``. ``equation_table()`` (``equations.py``) lists which module holds which equation.
"""

from .attention import Attention, AttentionConfig, AttentionOutput, visual_motion
from .cusum import ArmMotionFilter, CusumDetector, MotionConfig
from .perception import BeliefStore, PerceptionConfig, PerceptionStack
from .protoobject import ProtoobjectConfig, ProtoobjectSelf
from .reward import IntrinsicReward, RewardConfig
from .segmentation import Segmentation, Segments
from .top_down import LinePrior, TopDown, TopDownConfig
from .touch import TouchConfig, touch_probability
from .usability import TABLE_II, Usability, UsabilityConfig, UsabilityGate
from .visual_field import NodeGrid, VisualField, VisualFieldConfig
from .working_memory import WorkingMemory
from .wrapper import DEFAULT_SENSORS, OBJECT_COLUMNS, SelfPerception

__all__ = [
    "DEFAULT_SENSORS",
    "TABLE_II",
    "ArmMotionFilter",
    "Attention",
    "AttentionConfig",
    "AttentionOutput",
    "BeliefStore",
    "CusumDetector",
    "IntrinsicReward",
    "LinePrior",
    "MotionConfig",
    "NodeGrid",
    "PerceptionConfig",
    "PerceptionStack",
    "ProtoobjectConfig",
    "ProtoobjectSelf",
    "RewardConfig",
    "Segmentation",
    "Segments",
    "OBJECT_COLUMNS",
    "SelfPerception",
    "TopDown",
    "TopDownConfig",
    "TouchConfig",
    "Usability",
    "UsabilityConfig",
    "UsabilityGate",
    "VisualField",
    "VisualFieldConfig",
    "WorkingMemory",
    "touch_probability",
    "visual_motion",
]
