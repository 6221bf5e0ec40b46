"""Closed forms the deformed-shape tests check the generic code against: the Timoshenko cantilever
of a solid round link and the 2UPR–2PRU limbs' shares of the load (screw model, paper Eq. 21).

Cantilever clamped at B, loaded at A by (F, M), x the distance from B along s = (A − B)/L, ⊥ the part
normal to s; the section moment is M + (L − x)·s × F and

    θ(x) = [x·M⊥ + (L·x − x²/2)·s × F] / EI + x·(M·s)·s / GJ
    u(x) = [x²/2·M⊥ × s + (L·x²/2 − x³/6)·F⊥] / EI + x·F⊥ / kGA + x·(F·s)·s / EA

(at x = L with M = 0: the textbook F·L³/3EI + F·L/kGA and end slope F·L²/2EI).
"""

from __future__ import annotations

import numpy as np


def cantilever(design, B, A, force, moment, n: int = 30):
    """(points, u, theta), each ``(n, 3)``: stations from B to A (m), their displacement (m) and
    section rotation (rad), base axes, for a load (N, N·m) at A on the design's round link."""
    B, A, F, M = (np.asarray(v, float) for v in (B, A, force, moment))
    L = float(np.linalg.norm(A - B))
    s = (A - B) / L
    EI, GJ = design.E * design.inertia, design.G * design.polar_inertia
    EA, kGA = design.E * design.area, design.G * design.k_shear * design.area
    Fa, Ma = (F @ s) * s, (M @ s) * s
    Fp, Mp = F - Fa, M - Ma
    x = np.linspace(0.0, L, int(n))[:, None]
    theta = (x * Mp + (L * x - x**2 / 2) * np.cross(s, Fp)) / EI + x * Ma / GJ
    u = ((x**2 / 2) * np.cross(Mp, s) + (L * x**2 / 2 - x**3 / 6) * Fp) / EI + x * Fp / kGA + x * Fa / EA
    return B + x * s, u, theta


def limb_shares(W_L, C_L, D_M) -> np.ndarray:
    """``(4, 6)`` each limb's wrench at o (N, N·m): W_L·f_L with f_L = C_L⁻¹·W_Lᵀ·D_M, its magnitudes
    in the W_L basis (``W_L`` (4, 6, 3), ``C_L`` (4, 3, 3), ``D_M`` (6,) m, rad)."""
    f_L = np.linalg.solve(C_L, np.einsum("lij,i->lj", W_L, D_M)[..., None])[..., 0]
    return np.einsum("lij,lj->li", W_L, f_L)


def wrench_at(wrench, origin, point) -> np.ndarray:
    """A wrench (f; m) given at ``origin`` moved to ``point``: (f; m + (origin − point) × f)."""
    w = np.asarray(wrench, float)
    return np.concatenate([w[..., :3], w[..., 3:] + np.cross(np.asarray(origin) - np.asarray(point), w[..., :3])], -1)


def timoshenko_clamped_pinned(E, G, kappa, rho, A, I, L, count: int, rotary: bool = True) -> np.ndarray:
    """The ``count`` lowest bending frequencies (Hz) of a uniform Timoshenko beam clamped at x = 0 and pinned
    at x = L (shear coefficient ``kappa``, rotary inertia ρ·I), from the exact frequency equation.

    With w = W·e^{kx}, ψ = Ψ·e^{kx} in κGA(w″ − ψ′) + ρAω²w = 0 and EIψ″ + κGA(w′ − ψ) + ρIω²ψ = 0:
    EI·κGA·k⁴ + (EI·ρA + κGA·ρI)·ω²·k² + ρAω²(ρIω² − κGA) = 0, roots k² = α², −β² (below the second
    spectrum), w = A₁ cosh αx + A₂ sinh αx + A₃ cos βx + A₄ sin βx and ψ = g(A₁ sinh αx + A₂ cosh αx) +
    h(A₃ sin βx − A₄ cos βx), g = (κGAα² + ρAω²)/(κGAα), h = (ρAω² − κGAβ²)/(κGAβ). Clamped: w = ψ = 0 at 0;
    pinned: w = ψ′ = 0 at L; the frequencies are the zeros of that 4 × 4 determinant in ω. Without shear
    and rotary inertia (G → ∞, ``rotary=False``: ρI = 0) they are (βL)²·√(EI/(ρA·L⁴)) with βL = 3.9266,
    7.0686, 10.2102, ….
    """
    from scipy.optimize import brentq

    kGA = kappa * G * A
    rI = rho * I if rotary else 0.0

    def det(w):
        z = np.roots([E * I * kGA, (E * I * rho * A + kGA * rI) * w**2, rho * A * w**2 * (rI * w**2 - kGA)])
        al, be = np.sqrt(z.real.max()), np.sqrt(-z.real.min())
        g = (kGA * al**2 + rho * A * w**2) / (kGA * al)
        h = (rho * A * w**2 - kGA * be**2) / (kGA * be)
        ch, sh, c, s = np.cosh(al * L), np.sinh(al * L), np.cos(be * L), np.sin(be * L)
        D = np.array([[1, 0, 1, 0], [0, g, 0, -h], [ch, sh, c, s],
                      [g * al * ch, g * al * sh, h * be * c, h * be * s]])
        return np.linalg.det(D) / ch**2

    unit = np.sqrt(E * I / (rho * A * L**4))
    grid = np.linspace(1.0, 20.0 * count**2, 400 * count**2) * unit
    values = [det(w) for w in grid]
    roots = []
    for k in range(len(grid) - 1):
        if np.sign(values[k]) != np.sign(values[k + 1]):
            roots.append(brentq(det, grid[k], grid[k + 1], xtol=1e-13 * unit))
            if len(roots) == count:
                break
    return np.array(roots) / (2 * np.pi)
