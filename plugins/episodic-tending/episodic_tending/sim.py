"""The simulation bridges of the machine-tending kinds (ElementKind.bridge points here)."""

from episodic_tending.sim_bin import BinBridge
from episodic_tending.sim_part import PartBridge
from episodic_tending.sim_tester import TestMachineBridge
from episodic_tending.sim_tray import TrayBridge

__all__ = ["BinBridge", "PartBridge", "TestMachineBridge", "TrayBridge"]
