"""Certified continuous safety (scene key ``safety: certified``; docs/certified.md).

- ``certified_free(mech, grid, workpiece, clearance, grid_free, joint_shapes=None)``: the
  certified B from the grid-mode B (``framework.space.certified.build``);
- ``certified_path_verdict(problem, lengths)``: ``certified_safe`` and the proven margins of
  any polyline of joint lengths (``framework.space.certified.verdict``);
- ``sampled_voxel_free``: the sampled voxel test, a reference for tests and benchmarks only.
"""

from framework.space.certified.build import certified_free
from framework.space.certified.reference import sampled_voxel_free
from framework.space.certified.verdict import certified_path_verdict

__all__ = ["certified_free", "certified_path_verdict", "sampled_voxel_free"]
