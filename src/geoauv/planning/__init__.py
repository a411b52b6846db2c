"""Motion planning by kinematic motions (seed §4.3–4.4, §5.5)."""

from .api import Plan, plan, plan_segments
from .controls import Controls, dynamic_controls
from .motion import Segment, Trajectory, chain_pose, motion_pose
from .planner import PlanOptions, PlanResult, search_chains
from .scaling import TimeScaling, cubic, custom, duration_for_limits, quintic, scaling_for

__all__ = [
    "Controls", "Plan", "PlanOptions", "PlanResult", "Segment", "TimeScaling",
    "Trajectory", "chain_pose", "cubic", "custom", "duration_for_limits", "dynamic_controls",
    "motion_pose", "plan",
    "plan_segments", "quintic", "scaling_for",
    "search_chains",
]
