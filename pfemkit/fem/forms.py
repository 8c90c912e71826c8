"""scikit-fem bases and weak forms shared by the P1 formulations.

The bases use the one-point centroid rule: with P1 displacements the
deformation gradient is constant per element, and every term whose
integrand is not constant (pressure mass terms) is assembled with a
degree-2 rule instead. The material state therefore lives at one point per
element, the centroid, which is also the paper's single Gauss point.
"""

from dataclasses import dataclass

import numpy as np
from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, LinearForm, MeshTri, asm
from skfem.helpers import ddot, grad

CENTROID = (np.array([[1.0 / 3.0], [1.0 / 3.0]]), np.array([0.5]))


@LinearForm
def internal_force(v, w):
    """``int P : grad v``."""
    return ddot(w["P"], grad(v))


@BilinearForm
def material_tangent(u, v, w):
    """``int grad v : A : grad u`` with ``A = dP/dF``."""
    return np.einsum("ijkl...,kl...,ij...->...", w["A"], grad(u), grad(v))


@BilinearForm
def vector_scalar(p, v, w):
    """``int (B : grad v) p``: rows are vector test functions."""
    return ddot(w["B"], grad(v)) * p


@BilinearForm
def scalar_vector(u, q, w):
    """``int q (C : grad u)``: rows are scalar test functions."""
    return ddot(w["C"], grad(u)) * q


@LinearForm
def scalar_source(q, w):
    """``int g q``."""
    return w["g"] * q


@BilinearForm
def mass(p, q, w):
    """``int p q``."""
    return p * q


@dataclass(frozen=True)
class Bases:
    """The skfem bases of one mesh: vector P1 and scalar P1 at the centroid."""

    mesh: MeshTri
    vector: Basis
    scalar: Basis

    @classmethod
    def build(cls, points, triangles):
        """Bases on the mesh with nodes ``points (N, 2)`` and elements ``triangles (M, 3)``."""
        mesh = MeshTri(np.ascontiguousarray(points.T, dtype=float), np.ascontiguousarray(triangles.T))
        vector = Basis(mesh, ElementVector(ElementTriP1()), quadrature=CENTROID)
        return cls(mesh, vector, vector.with_element(ElementTriP1()))

    @property
    def areas(self):
        """Element areas in the mesh's configuration."""
        return self.vector.dx[:, 0]

    def deformation_gradient(self, du):
        """Relative deformation gradient ``I + grad du`` per element, ``(M, 2, 2)``."""
        g = self.vector.interpolate(du).grad  # (2, 2, M, 1)
        return np.eye(2) + np.moveaxis(g[..., 0], -1, 0)

    def pressure_masses(self):
        """Exact P1 mass matrix and its centroid-rule (projected) counterpart."""
        exact = Basis(self.mesh, ElementTriP1(), intorder=2)
        return asm(mass, exact), asm(mass, self.scalar)
