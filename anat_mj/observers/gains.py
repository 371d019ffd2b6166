"""Gain design for the high-gain observers (thesis §3.1, eqs. 3.13–3.35).

Both designs are per joint, on the chain of integrators of one joint's
(position, velocity) pair: ``A`` is the ``m × m`` shift matrix and ``C = [1 0 … 0]``.
"""

from __future__ import annotations

from math import comb

import numpy as np

from anat_mj.errors import ScenarioError

__all__ = [
    "companion",
    "eigenvalues_from_w",
    "exp_hgo_gain",
    "exp_hgo_s_matrix",
    "hgo_scaled_gains",
    "vandermonde_gains",
]


def eigenvalues_from_w(w: float, order: int) -> np.ndarray:
    """The eigenvalue set λ_j = −w^j, j = 1..order, of eq. 3.26 (distinct for w ≠ 1).

    Args:
        w: Spread parameter, > 0 and ≠ 1 (w = 1 makes every λ coincide and the
            Vandermonde matrix singular).
        order: Number of observer states per joint.
    """
    if not (np.isfinite(w) and w > 0 and w != 1):
        raise ScenarioError(f"hgo.w: expected a finite number > 0 and != 1, got {w!r}")
    return -(float(w) ** np.arange(1, order + 1))


def vandermonde_gains(lambdas: np.ndarray) -> np.ndarray:
    """K(λ) = −V(λ)⁻¹ [λ_1^m … λ_m^m]ᵀ (eq. 3.25), V rows ``[λ_i^{m−1} … λ_i 1]`` (eq. 3.23).

    With these gains the companion matrix A − KC of eq. 3.22 has exactly the
    eigenvalues λ (K holds the coefficients of the monic polynomial with roots λ).

    Args:
        lambdas: (m,) distinct eigenvalues [1/s].

    Returns:
        (m,) gain vector K.
    """
    lam = np.asarray(lambdas, dtype=float)
    m = lam.size
    if np.unique(lam).size != m:
        raise ScenarioError(f"hgo: eigenvalues must be distinct, got {lam.tolist()}")
    V = lam[:, None] ** np.arange(m - 1, -1, -1)[None, :]
    return -np.linalg.solve(V, lam**m)


def companion(K: np.ndarray) -> np.ndarray:
    """A − KC of eq. 3.22 for gain vector K (first column −K, ones above the diagonal)."""
    m = K.size
    Acl = np.eye(m, k=1)
    Acl[:, 0] = -K
    return Acl


def hgo_scaled_gains(w: float, T: float, order: int = 2) -> np.ndarray:
    """Gains of eq. 3.27 for one joint: ``T^{−j} K_j``, j = 1..order.

    The scaling Λ⁻¹(T) (eqs. 3.14, 3.20) divides every eigenvalue of A − KC by T,
    so the observer's poles are −w^j / T.

    Args:
        w: Eigenvalue spread (eq. 3.26).
        T: High-gain parameter, in (0, 1) (eq. 3.13).
        order: States per joint.
    """
    if not (np.isfinite(T) and 0 < T < 1):
        raise ScenarioError(f"hgo.T: expected a number in (0, 1), got {T!r}")
    K = vandermonde_gains(eigenvalues_from_w(w, order))
    return K / T ** np.arange(1, order + 1)


def exp_hgo_s_matrix(theta: float, order: int = 2) -> np.ndarray:
    """S_θ solving θS + AᵀS + SA = CᵀC (eq. 3.33), in closed form.

    ``S_ij = (−1)^{i+j} C(i+j−2, j−1) / θ^{i+j−1}`` (1-based). Eq. 3.34 prints the
    5×5 case with several wrong entries (e.g. 24/θ⁵ and 1/θ⁵ where the symmetric
    closed form gives 1/θ⁵ and 4/θ⁵); this is the exact solution.

    Args:
        theta: Tuning parameter θ > 0 [1/s].
        order: States per joint.
    """
    number = isinstance(theta, (int, float)) and not isinstance(theta, bool)
    if not (number and theta > 0 and np.isfinite(theta)):
        raise ScenarioError(f"hgo_exp.theta: expected a finite number > 0, got {theta!r}")
    idx = np.arange(1, order + 1)
    S = np.empty((order, order))
    for i in idx:
        for j in idx:
            S[i - 1, j - 1] = (-1) ** (i + j) * comb(i + j - 2, j - 1) / theta ** (i + j - 1)
    return S


def exp_hgo_gain(theta: float, order: int = 2) -> np.ndarray:
    """Gain S_θ⁻¹Cᵀ of eq. 3.32: ``C(m, j) θ^j``, j = 1..m; all poles at −θ."""
    return np.linalg.solve(exp_hgo_s_matrix(theta, order), np.eye(order)[0])
