"""Quaternion to rotation matrix, shared by the packages that may not import each other.

``q_BN = [w, x, y, z]`` (scalar first) rotates body-frame vectors into N (docs/conventions.md):
``x_N = R(q) x_B`` with the usual

    R = [[1 - 2(y^2 + z^2), 2(xy - wz),       2(xz + wy)],
         [2(xy + wz),       1 - 2(x^2 + z^2), 2(yz - wx)],
         [2(xz - wy),       2(yz + wx),       1 - 2(x^2 + y^2)]]

(Shuster, "A survey of attitude representations", J. Astronaut. Sci. 41(4), 1993, eq. 161 with
the scalar first and the active sense). The quaternion is used as given (not normalised).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def dcm_from_quat(q: Sequence[float] | np.ndarray) -> np.ndarray:
    """``R_NB`` of ``q_BN = [w, x, y, z]`` (module docstring)."""
    w, x, y, z = (float(c) for c in q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
