"""msgs_config.attitude: the shared quaternion-to-matrix and sensor-mount rotation."""

from __future__ import annotations

import math

import numpy as np

from gnc_nodes.attitude_command import dcm_from_quat as gnc_dcm
from msgs_config.attitude import dcm_from_quat, mount_R_BS


def test_dcm_matches_a_rotation_about_z_and_vectorises() -> None:
    th = 0.7
    R = dcm_from_quat([math.cos(th / 2), 0.0, 0.0, math.sin(th / 2)])
    assert np.allclose(R, [[math.cos(th), -math.sin(th), 0.0], [math.sin(th), math.cos(th), 0.0],
                           [0.0, 0.0, 1.0]], atol=1e-15)
    rng = np.random.default_rng(3)
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    Rs = dcm_from_quat(q)
    assert Rs.shape == (5, 3, 3)
    for k in range(5):
        assert np.allclose(Rs[k], dcm_from_quat(q[k]), atol=1e-15)
        assert np.allclose(Rs[k], gnc_dcm(q[k]), atol=1e-15)  # the flight software's own copy
        assert np.allclose(Rs[k] @ Rs[k].T, np.eye(3), atol=1e-12)


def test_mount_is_a_right_handed_rotation_with_z_on_the_boresight() -> None:
    R = mount_R_BS([0.2, -0.1, 1.0], [1.0, 0.3, 0.0])
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-15) and np.linalg.det(R) > 0
    b = np.array([0.2, -0.1, 1.0])
    assert np.allclose(R[:, 2], b / np.linalg.norm(b), atol=1e-15)
    assert np.allclose(mount_R_BS([1, 0, 0], [0, 1, 0]), [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
