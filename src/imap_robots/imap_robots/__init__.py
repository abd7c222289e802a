"""Robot models for IMAP: Jido (PA10-6C on a Neobotix-class base) with its gripper or a Barrett BH8."""
from .human import Human
from .robot import Robot, RobotData, load

__all__ = ["Human", "Robot", "RobotData", "load"]
