"""Mechanisms: one interface (``Mechanism``), vectorised over many poses / length tuples."""

from framework.model.mechanisms.base import Mechanism
from framework.model.mechanisms.joint_space import JointSpace
from framework.model.mechanisms.planar_3rpr import Planar3RPR
from framework.model.mechanisms.two_rod import TwoRod

__all__ = ["Mechanism", "Planar3RPR", "JointSpace", "TwoRod"]
