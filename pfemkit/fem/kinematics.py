"""Plane-strain kinematics on in-plane 2x2 tensors, vectorised and complex-safe."""

import numpy as np


def embed_plane_strain(f2):
    """3x3 deformation gradient with ``f33 = 1`` from in-plane ``(n, 2, 2)`` arrays."""
    f3 = np.zeros((f2.shape[0], 3, 3), dtype=f2.dtype)
    f3[:, :2, :2] = f2
    f3[:, 2, 2] = 1.0
    return f3


def det2(a):
    """Determinant of ``(n, 2, 2)`` arrays."""
    return a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]


def inv_transpose2(a):
    """``a^{-T}`` of ``(n, 2, 2)`` arrays."""
    d = det2(a)
    out = np.empty_like(a)
    out[:, 0, 0] = a[:, 1, 1] / d
    out[:, 0, 1] = -a[:, 1, 0] / d
    out[:, 1, 0] = -a[:, 0, 1] / d
    out[:, 1, 1] = a[:, 0, 0] / d
    return out


def to_field(a):
    """Move the leading point axis of ``(n, ...)`` to skfem's ``(..., n, 1)`` layout."""
    return np.moveaxis(a, 0, -1)[..., None]
