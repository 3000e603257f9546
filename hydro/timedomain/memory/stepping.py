"""Stepping the memory: the exact zero- and first-order-hold discretisation (one home for both), and the direct
trapezoidal convolution used as the reference.

docs/theory/radiation_memory.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla


def convolution_memory(K, dt, xd):
    """Reference memory by direct convolution (trapezoidal rule): mu_n = dt [sum_{k=0}^{n} K_k xd_{n-k}
    - (K_0 xd_n + K_n xd_0)/2], K sampled at t_k = k dt (k < n_K; zero beyond). K (n_K, 5, 5) or (n_K,), xd (n, 5)
    or (n,) -> mu with the shape of xd. Done by FFT convolution per coupling (exact to rounding)."""
    from scipy.signal import fftconvolve

    K = np.asarray(K, float)
    xd = np.asarray(xd, float)
    scalar = K.ndim == 1
    if scalar:
        K = K[:, None, None]
        xd = xd[:, None]
    n = xd.shape[0]
    nK = K.shape[0]
    mu = np.zeros((n, K.shape[1]))
    Kn = np.zeros((n,) + K.shape[1:])
    Kn[:min(n, nK)] = K[:min(n, nK)]
    for i in range(K.shape[1]):
        for j in range(K.shape[2]):
            if not np.any(K[:, i, j]):
                continue
            full = fftconvolve(Kn[:, i, j], xd[:, j])[:n]
            mu[:, i] += full - 0.5 * (Kn[0, i, j] * xd[:, j] + Kn[:, i, j] * xd[0, j])
    mu *= dt
    return mu[:, 0] if scalar else mu


@dataclass
class DiscreteRadiationStateSpace:
    """Exact discretisation for a fixed step dt: z_{n+1} = Ad z_n + Bd0 xd_n + Bd1 xd_{n+1}, mu_n = Cd z_n.
    ZOH (xd constant over the step): Bd1 = 0. FOH (xd linear over the step): both terms."""

    Ad: np.ndarray
    Bd0: np.ndarray
    Bd1: np.ndarray
    Cd: np.ndarray
    dt: float
    method: str

    @property
    def n_states(self):
        return self.Ad.shape[0]

    def step(self, z, xd, xd_next=None):
        """One step: z_{n+1} from z_n, xd_n (and xd_{n+1} for FOH; defaults to xd_n)."""
        zn = self.Ad @ z + self.Bd0 @ xd
        if self.method == "foh":
            zn = zn + self.Bd1 @ (xd if xd_next is None else xd_next)
        return zn

    def simulate(self, xd, z0=None):
        """mu_n for an input sequence xd (n, 5) sampled at t_n = n dt; returns (n, 5)."""
        xd = np.asarray(xd, float)
        z = np.zeros(self.n_states) if z0 is None else np.asarray(z0, float)
        mu = np.zeros((xd.shape[0], self.Cd.shape[0]))
        for k in range(xd.shape[0]):
            mu[k] = self.Cd @ z
            if k + 1 < xd.shape[0]:
                z = self.step(z, xd[k], xd[k + 1])
        return mu


def hold_discretisation(Ac: np.ndarray, Bc: np.ndarray, dt: float, method: str = "foh"):
    """Exact discretisation of sd = Ac s + Bc u over a step dt by the matrix exponential of an augmented matrix
    (Van Loan). Returns (Phi, G0, G1) with s_{n+1} = Phi s_n + G0 u_n + G1 u_{n+1}:
    ZOH (u constant over the step)  expm([[Ac, Bc], [0, 0]] dt) = [[Phi, G0], [0, I]],  G1 = 0;
    FOH (u linear over the step)    expm([[Ac dt, Bc dt, 0], [0, 0, I], [0, 0, 0]]) = [[Phi, P1, P2], ...],
                                    G0 = P1 - P2, G1 = P2."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"time step must be positive, got {dt}")
    Ac, Bc = np.asarray(Ac, float), np.asarray(Bc, float)
    n, m = Bc.shape
    if method == "zoh":
        E = np.zeros((n + m, n + m))
        E[:n, :n] = Ac * dt
        E[:n, n:] = Bc * dt
        X = sla.expm(E)
        return X[:n, :n], X[:n, n:], np.zeros((n, m))
    if method == "foh":
        E = np.zeros((n + 2 * m, n + 2 * m))
        E[:n, :n] = Ac * dt
        E[:n, n:n + m] = Bc * dt
        E[n:n + m, n + m:] = np.eye(m)
        X = sla.expm(E)
        P1, P2 = X[:n, n:n + m], X[:n, n + m:]
        return X[:n, :n], P1 - P2, P2
    raise ValueError("method must be 'zoh' or 'foh'")


def discretise(ss, dt, method="zoh"):
    """The memory zd = Ar z + Br xd, mu = Cr z stepped exactly with a zero- or first-order hold of xd
    (hold_discretisation). `ss` is a RadiationStateSpace (or anything with Ar, Br, Cr)."""
    Ad, Bd0, Bd1 = hold_discretisation(ss.Ar, ss.Br, dt, method)
    return DiscreteRadiationStateSpace(Ad, Bd0, Bd1, np.asarray(ss.Cr, float).copy(), float(dt), method)
