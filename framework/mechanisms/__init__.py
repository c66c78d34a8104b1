"""Mechanisms: one interface (``Mechanism``), vectorised over many poses / length tuples."""

from framework.mechanisms.base import Mechanism
from framework.mechanisms.joint_space import JointSpace
from framework.mechanisms.planar_3rpr import Planar3RPR
from framework.mechanisms.two_rod import TwoRod

__all__ = ["Mechanism", "Planar3RPR", "JointSpace", "TwoRod"]
