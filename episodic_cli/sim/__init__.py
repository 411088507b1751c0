"""The simulated cell: a deterministic top-down pymunk world, its bridges and lead-through.

Importing this package imports pymunk; the domain (model, learn, run) must not.
"""

from episodic_cli.sim.bridge import Bridge, MotionStatus, Obstacle, RobotArm, Tool
from episodic_cli.sim.leadthrough import LeadThrough
from episodic_cli.sim.parts import PartInfo
from episodic_cli.sim.snapshot import Snapshot
from episodic_cli.sim.world import SimError, World

__all__ = [
    "Bridge",
    "LeadThrough",
    "MotionStatus",
    "Obstacle",
    "PartInfo",
    "RobotArm",
    "SimError",
    "Snapshot",
    "Tool",
    "World",
]
