"""The internal variables every material in pfemkit carries.

The state lives on the particles between steps and is interpolated to the
quadrature points for a solve. It is the same for all built-in models so
that any model can be swapped without touching the particle cloud:

``bbar_e``
    isochoric elastic left Cauchy-Green tensor, full 3x3 (plane strain keeps
    the out-of-plane component), shape ``(n, 3, 3)``;
``Je``
    elastic volume ratio ``det Fe`` (plastic flow is isochoric, so it is also
    ``det F``), shape ``(n,)``;
``alpha``
    equivalent plastic strain (the hardening variable), shape ``(n,)``.
"""

from dataclasses import dataclass

import numpy as np

# Particles store the symmetric plane-strain tensor by these components.
VOIGT = ((0, 0), (1, 1), (2, 2), (0, 1))


@dataclass(frozen=True)
class MaterialState:
    """Internal variables at ``n`` points (see the module docstring)."""

    bbar_e: np.ndarray
    Je: np.ndarray
    alpha: np.ndarray

    @classmethod
    def virgin(cls, n):
        """The undeformed, unyielded state at ``n`` points."""
        return cls(np.tile(np.eye(3), (n, 1, 1)), np.ones(n), np.zeros(n))

    def __len__(self):
        return self.Je.shape[0]

    def to_columns(self):
        """Flatten to a ``(n, 6)`` real array: 4 components of ``bbar_e``, ``Je``, ``alpha``."""
        comps = [self.bbar_e[:, i, j] for i, j in VOIGT]
        return np.column_stack(comps + [self.Je, self.alpha])

    @classmethod
    def from_columns(cls, cols):
        """Inverse of :meth:`to_columns`."""
        n = cols.shape[0]
        b = np.zeros((n, 3, 3), dtype=cols.dtype)
        for k, (i, j) in enumerate(VOIGT):
            b[:, i, j] = cols[:, k]
            b[:, j, i] = cols[:, k]
        return cls(b, cols[:, 4].copy(), cols[:, 5].copy())

    def repeat(self, times):
        """The state tiled ``times`` over (used to batch complex-step evaluations)."""
        return MaterialState(np.tile(self.bbar_e, (times, 1, 1)), np.tile(self.Je, times), np.tile(self.alpha, times))
