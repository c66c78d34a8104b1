"""Kinematics of the planar 3-RPR: IK/FK round trips, the Jacobian identity, FK solution count."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from framework.base.errors import TripodError
from framework.model.mechanisms import Planar3RPR

MECHS = [Planar3RPR(), Planar3RPR(theta=1.5, r=0.3, lmin=0.2, lmax=2.5, jmin=0.0, aspect=-1, phi_range=None)]


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(-0.8, 0.8), y=st.floats(-0.8, 0.8), phi=st.floats(-math.pi + 1e-3, math.pi - 1e-3),
    which=st.integers(0, 1),
)
def test_fk_recovers_the_pose(x, y, phi, which):
    mech = MECHS[which]
    pose = np.array([x, y, phi])
    # at a singularity (J = 0) the FK roots merge and are ill-conditioned
    assume(abs(mech.jacobian(pose)) > 1e-3)
    L = mech.ik(pose)
    poses, valid = mech.fk_all(L[None])
    assert valid[0].any()
    err = np.nanmin(np.abs(poses[0][valid[0]] - pose).max(axis=1))
    assert err < 1e-8
    # every solution returned has the same joint lengths
    assert np.allclose(mech.ik(poses[0][valid[0]]), L, atol=1e-9)


def test_round_trip_2000_random_poses():
    rng = np.random.default_rng(7)
    mech = MECHS[0]
    P = np.column_stack([rng.uniform(-0.6, 0.6, 2000), rng.uniform(-0.6, 0.6, 2000), rng.uniform(-3, 3, 2000)])
    poses, valid = mech.fk_all(mech.ik(P))
    err = np.nanmin(np.where(valid[..., None], np.abs(poses - P[:, None]), np.inf).max(axis=2), axis=1)
    assert err.max() < 1e-10
    assert valid.sum(axis=1).max() <= 4


def test_jacobian_identity_by_finite_differences():
    """Eq. 7: J = 8 l1 l2 l3 det(d(l1, l2, l3)/d(x, y, phi))."""
    rng = np.random.default_rng(1)
    for mech in MECHS:
        for _ in range(50):
            p = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)])
            e = 1e-6
            D = np.column_stack([(mech.ik(p + e * u) - mech.ik(p - e * u)) / (2 * e) for u in np.eye(3)])
            ref = 8 * np.prod(mech.ik(p)) * np.linalg.det(D)
            assert mech.jacobian(p) == pytest.approx(ref, rel=1e-5, abs=1e-7)


def test_singularities_and_aspect():
    mech = MECHS[0]
    th, r = mech.theta, mech.r
    assert mech.jacobian(np.array([0.1, 0.2, 0.0])) == 0.0
    phi = 0.7
    rad = math.sqrt(th**2 - 2 * th * r * math.cos(phi) + r**2)
    assert abs(mech.jacobian(np.array([rad, 0.0, phi]))) < 1e-12
    assert mech.in_aspect(np.array([0.0, 0.0, 0.7]))
    assert not mech.in_aspect(np.array([0.0, 0.0, -0.7]))  # J < 0
    assert not mech.in_aspect(np.array([0.0, 0.0, math.radians(120)]))  # phi out of range


def test_workspace_violation_amounts():
    mech = MECHS[0]
    v = mech.workspace_violations(np.array([0.0, 0.0, math.radians(95)]))
    assert v["phi above phi_range"] == pytest.approx(5.0)
    far = mech.workspace_violations(np.array([0.0, 0.0, 0.05]))
    assert far["aspect margin aspect*J >= jmin"] > 0


@pytest.mark.parametrize(
    "kwargs, word",
    [({"lmin": 1.0, "lmax": 1.0}, "lmin"), ({"aspect": 2}, "aspect"), ({"jmin": -1}, "jmin"),
     ({"phi_range": (10, 5)}, "phi_range"), ({"r": 0}, "theta and r")],
)
def test_bad_mechanism_parameters(kwargs, word):
    with pytest.raises(TripodError, match=word):
        Planar3RPR(**kwargs)


def test_two_rod_fk_is_circle_intersection():
    from framework.model.mechanisms import TwoRod

    mech = TwoRod(d=1.2)
    rng = np.random.default_rng(2)
    P = np.column_stack([rng.uniform(-1, 1, 500), rng.uniform(0.05, 1, 500)])
    poses, valid = mech.fk_all(mech.ik(P))
    assert valid.all()
    assert np.abs(poses[:, 0] - P).max() < 1e-10  # solution 0 is the y > 0 branch
    assert np.allclose(poses[:, 1, 1], -P[:, 1])
    # J = l1 l2 det(dl/dp)
    p = P[0]
    e = 1e-6
    D = np.column_stack([(mech.ik(p + e * u) - mech.ik(p - e * u)) / (2 * e) for u in np.eye(2)])
    assert mech.jacobian(p) == pytest.approx(np.prod(mech.ik(p)) * np.linalg.det(D), rel=1e-6)
