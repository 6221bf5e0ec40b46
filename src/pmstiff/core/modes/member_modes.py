"""Natural modes with the members' own mass along their length (``Mechanism.modes(..., elements=n)``).

The model is the augmented tree of :mod:`pmstiff.core.loads.virtual_tree` with every member split into
``n`` equal pieces, a 6-D spring at the end of each (the pieces' Timoshenko stiffness in a row, as
for the nonlinear statics). The member's mass goes where its deflection goes: the springs split
the member into rigid bodies, and each body carries the half pieces on either side of its spring
point as rigid rods with their mass ρ·A·ℓ, centre and rotary inertia (ρ·(I_y + I_z)·ℓ about the
axis, ρ·I·ℓ + m·ℓ²/12 about the section's axes). The body at node k thus carries the member from
midway before node k to midway after it (the rigid-finite-element lumping, second order in 1/n);
the ``from`` body carries the first half piece, the body after the last spring the last one.
URDF links keep their inertia on the body that carries them; the payload sits on its frame.

M is the joint-space inertia of that tree at the configuration (Pinocchio's ``crba``, computed by
:class:`pmstiff.core.modes.tree_inertia.TreeKinematics` without a Pinocchio ``Data`` of the large tree); K the
springs' stiffness and the compliant actuators'; the locked actuators are held. The closures are
eliminated by coordinate partitioning (a pivoted QR picks the dependent coordinates), so that the
reduced matrices cost O(nv²) per closure row: 16 springs per member on the 6-UPS (nv = 597) take
about 0.4 s. On the motions
that keep every loop closed:

- idle motions (no spring moves, the platform still: a rod spinning between two spherical joints)
  have no stiffness; they stay free and are condensed out of the mass, as in
  :mod:`pmstiff.core.modes.natural`; any other motion without deflection is a SingularPoseError;
- directions with no mass (the eigenvalues of the reduced mass below ``MASS_RTOL`` of its largest)
  are condensed statically (Guyan, exact for massless coordinates), so the generalised
  eigenproblem (K_c, M_r) has only the mass-carrying ones: ``count`` above their number is an
  InputError.

As n grows the frequencies converge to those of the consistent-mass Timoshenko frame model
(:func:`pmstiff.fea.modes`), the members' own bending modes included (docs/loads.md, section 7).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ...errors import InputError, SingularPoseError
from ..kinematics import model as model_mod
from ..kinematics.mobility import null_space
from ..loads import virtual_tree
from ..loads.inertia import payload_inertia
from ..loads.virtual_tree import piece_names
from .mode_record import Modes, name_members
from .tree_inertia import TreeKinematics, add_member_inertias

MASS_RTOL = 1e-10          # reduced-mass eigenvalues below this × the largest: directions without mass
RANK_RTOL = 1e-10          # singular values below this × the largest: the kernel (length-scaled)
MAX_ELEMENTS = 32


class TooFewModes(InputError):
    """``count`` above the modes with mass of the model (an InputError that says how many it has)."""


def check_elements(elements) -> int:
    """``elements`` as a whole number of springs per member, 1 to :data:`MAX_ELEMENTS`.

    Raises:
        InputError: anything else.
    """
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or \
            not 1 <= elements <= MAX_ELEMENTS:
        raise InputError(f"elements = {elements!r}: expected a whole number of springs per member, "
                         f"1 to {MAX_ELEMENTS} (or None: chosen from the members' mass)")
    return int(elements)


class MemberModal:
    """The mass and stiffness of ``mech`` with ``pieces`` springs per member at the configuration ``q``."""

    def __init__(self, mech, q: np.ndarray, pieces: int) -> None:
        self.mech, self.pieces = mech, pieces
        self.tree = virtual_tree.build(mech.model, virtual_tree.member_springs(mech, q, pieces))
        model = self.model = self.tree.model
        kin = self.kin = TreeKinematics(mech, self.tree, q)
        bodies = [model.inertias[j].copy() for j in range(model.njoints)]
        self.member_parts = add_member_inertias(mech, self.tree, kin, pieces)
        p = mech.description.payload
        if p is not None:                                  # the payload counts with the bodies
            f = model.frames[mech.frame_id(p.frame or mech.platform_frame)]
            j = int(f.parentJoint)
            bodies[j] = bodies[j] + f.placement.act(payload_inertia(p))
        self.bodies = bodies
        self.M = kin.mass()
        nv = model.nv
        K = np.zeros((nv, nv))
        elastic = np.zeros(nv, bool)
        for s, cols in self.tree.springs:
            K[np.ix_(cols, cols)] = s.K
            elastic[cols] = True
        act = self.tree.v_index[mech.linkage.actuator_v]
        for a, k in mech.actuator_stiffness.items():
            c = act[mech.actuators.index(a)]
            K[c, c] = k
            elastic[c] = True
        self.K = K
        locked = [act[i] for i, a in enumerate(mech.actuators) if a not in mech.actuator_stiffness]
        self.free = np.setdiff1d(np.arange(nv), locked)
        self.elastic = elastic
        scale = model_mod.velocity_scale(model, mech.length_scale)
        for s, cols in self.tree.springs:
            scale[cols] = np.where(np.array(s.axes) < 3, mech.length_scale, 1.0)
        self.scale = scale
        rows = []
        for c in mech.closures:
            J1, J2 = (kin.frame_jacobian(mech.frame_id(f)) for f in (c.frame1, c.frame2))
            rows.append((J2 - J1)[:3] / mech.length_scale)
            if c.kind == "6d":
                rows.append((J2 - J1)[3:])
        self.Jc = np.concatenate(rows) if rows else np.zeros((0, nv))
        self.platform = mech.frame_id(mech.platform_frame)
        self.Jo = kin.frame_jacobian(self.platform)

    def solve(self, count: int):
        """The ``count`` lowest modes: (frequencies (Hz), X ``(nv, count)`` mass-normalised SI motions,
        number of mass-carrying modes, static motions R ``(nv, 6)`` per unit platform twist or None).

        Raises:
            InputError: ``count`` above the number of modes with mass, or no mass.
            SingularPoseError: a closure-keeping motion without deflection moves the platform, or the
                reduced stiffness is not positive definite.
        """
        mech, f = self.mech, self.free
        S = self.scale[f]
        L = mech.length_scale
        Jc = self.Jc[:, f] * S
        Jo = self.Jo[:, f] * S * np.r_[[1 / L] * 3, [1.0] * 3][:, None]
        basis = _Kernel(Jc)
        # Idle motions: passive coordinates only, loops closed, platform still (no stiffness, condensed out
        # of the mass); a passive motion that keeps the loops closed and moves the platform is a mobility.
        pc = np.flatnonzero(~self.elastic[f])
        Zp = null_space(Jc[:, pc], RANK_RTOL)
        if Zp.shape[1]:
            Zi = null_space(np.vstack([Jc[:, pc], Jo[:, pc]]), RANK_RTOL)
            if Zi.shape[1] < Zp.shape[1]:
                raise SingularPoseError(f"{mech.name}: a mode has no stiffness: the locked mechanism keeps a mobility "
                                        "(a motion of its passive joints moves the platform without deflecting "
                                        "anything)")
            Zp = Zi
        Ks = self.K[np.ix_(f, f)] * S[:, None] * S[None, :]
        Ms = self.M[np.ix_(f, f)] * S[:, None] * S[None, :]
        G, M_N = basis.reduce(Ks), basis.reduce(Ms)
        B = basis.right(Jo)
        if Zp.shape[1]:
            W = np.zeros((len(f), Zp.shape[1]))
            W[pc] = Zp
            W = W[basis.ind]                                   # the idle motions in kernel coordinates
            Q = np.linalg.qr(W, mode="complete")[0]
            Wp = Q[:, W.shape[1]:]
            G, B = Wp.T @ G @ Wp, B @ Wp
            Mzz, Mpz = W.T @ M_N @ W, Wp.T @ M_N @ W
            Mzz_inv = np.linalg.pinv(Mzz, rcond=1e-12, hermitian=True)
            M_eff = Wp.T @ M_N @ Wp - Mpz @ Mzz_inv @ Mpz.T
        else:
            M_eff = M_N
        G = (G + G.T) / 2
        lam, V = np.linalg.eigh((M_eff + M_eff.T) / 2)
        top = lam[-1] if len(lam) else 0.0
        heavy = lam > MASS_RTOL * top if top > 0 else np.zeros(len(lam), bool)
        massive = int(heavy.sum())
        if massive == 0:
            raise InputError(f"{mech.name}: no mode has mass (no moving link has an <inertial>, no member a "
                             "density, no payload); expected masses (docs/format.md 3.7)")
        if count > massive:
            raise TooFewModes(f"count = {count}: {mech.name} has {massive} mode(s) with mass at this configuration "
                              f"with {self.pieces} spring(s) per member; expected count <= {massive}")
        Vr, V0 = V[:, heavy], V[:, ~heavy]
        Grr = Vr.T @ G @ Vr
        try:
            if V0.shape[1]:
                G0r = V0.T @ G @ Vr
                B0 = scipy.linalg.cho_solve(scipy.linalg.cho_factor(V0.T @ G @ V0), G0r)
                Grr = Grr - G0r.T @ B0
            else:
                B0 = np.zeros((0, massive))
            w2, A = scipy.linalg.eigh((Grr + Grr.T) / 2, np.diag(lam[heavy]), subset_by_index=[0, count - 1])
        except np.linalg.LinAlgError:
            raise SingularPoseError(f"{mech.name}: a mode has no stiffness (the reduced stiffness is not positive "
                                    "definite)") from None
        if w2[0] <= 0:
            raise SingularPoseError(f"{mech.name}: a mode has no stiffness (the reduced stiffness is not positive "
                                    "definite)")
        Y = Vr @ A - V0 @ (B0 @ A)                          # the modes in the reduced coordinates
        if Zp.shape[1]:
            Y = Wp @ Y - W @ (Mzz_inv @ (Mpz.T @ Y))
        X = np.zeros((self.model.nv, count))
        X[f] = S[:, None] * basis.expand(Y)
        X /= np.sqrt(np.einsum("ik,ij,jk->k", X, self.M, X))
        static = self._static(G, B, (Wp if Zp.shape[1] else None), basis, S)
        return np.sqrt(w2) / (2 * np.pi), X, massive, static

    def _static(self, G, B, Wp, basis, S):
        """``(nv, 6)`` the least-strain-energy motion per unit platform twist (SI), None where the
        platform is rigid in some direction. Its idle part is left out: the modes are M-orthogonal to it."""
        Gi_Bt = np.linalg.solve(G, B.T)
        C = B @ Gi_Bt
        if np.linalg.matrix_rank(C, tol=1e-12 * max(np.abs(C).max(), 1e-300)) < 6:
            return None
        L = self.mech.length_scale
        y = Gi_Bt @ np.linalg.inv(C)
        R = np.zeros((self.model.nv, 6))
        R[self.free] = S[:, None] * basis.expand(y if Wp is None else Wp @ y) / np.r_[[L] * 3, [1.0] * 3][None, :]
        return R

    def shares(self, X: np.ndarray) -> tuple[np.ndarray, dict]:
        """The platform's share ``(count,)`` and each member's ``{name: (count,)}`` of the kinetic energy of
        the mass-normalised modes X: the bodies moving rigidly with the platform frame, the half pieces."""
        kin, model, f = self.kin, self.model, self.free
        jp = int(model.frames[self.platform].parentJoint)

        def jac(j):
            J = np.zeros((6, model.nv))
            J[:, kin.support[j]] = kin.cols[:, kin.support[j]]
            return J[:, f] * self.scale[f]

        Jp = jac(jp)
        ref = max(np.abs(Jp).max(), 1e-300)

        def energy(j, inertia):
            V = kin.velocities(j, X)
            return np.einsum("ik,ij,jk->k", V, kin.oMi[j].act(inertia).matrix(), V)

        platform = np.zeros(X.shape[1])
        for j, inertia in enumerate(self.bodies):
            if j and inertia.mass > 0 and (j == jp or np.abs(jac(j) - Jp).max() <= 1e-9 * ref):
                platform += energy(j, inertia)
        members = {name: sum(energy(j, inertia) for j, inertia in parts) for name, parts in self.member_parts.items()}
        return platform, members

    def dq(self, X: np.ndarray, sm) -> np.ndarray:
        """``(count, nv + n_virtual)`` the modes X on the light-member model's columns (:class:`Modes` ``dq``):
        the rigid tree's velocities, each member's deflection twist at ``to`` (the sum of its pieces'
        twists moved there, base axes), each compliant joint's soft axes."""
        nv, tree, kin, model = self.mech.model.nv, self.tree, self.kin, self.model
        springs = {s.name: (s, cols) for s, cols in tree.springs}
        out = np.zeros((X.shape[1], nv + sm.n_e - len(sm.act_k)))
        out[:, :nv] = X[tree.v_index].T
        c = nv
        for m, *_ in sm.member_blocks:
            fb = model.frames[self.mech.frame_id(m.to_frame)]
            b = (kin.oMi[int(fb.parentJoint)] * fb.placement).translation
            for name in piece_names(m.name, self.pieces):
                s, cols = springs[name]
                M = kin.points[s.name]
                v, w = M.rotation @ X[cols[:3]], M.rotation @ X[cols[3:]]
                out[:, c:c + 3] += (v + np.cross(w, (b - M.translation)[:, None], axis=0)).T
                out[:, c + 3:c + 6] += w.T
            c += 6
        for name, _, axes, *_ in sm.joint_blocks:
            _, cols = springs[f"joint {name}"]
            out[:, c:c + len(axes)] = X[cols].T
            c += len(axes)
        return out


def modes(mech, q: np.ndarray, count: int, pieces: int, columns, sm) -> Modes:
    """The ``count`` lowest modes with ``pieces`` springs per member as a :class:`Modes` (``error`` None).

    ``columns`` and ``sm``: the light-member model's columns and stiffness model (:class:`pmstiff.core.modes.natural.ModalModel`)
    on which ``dq`` is given. Raises: as :meth:`MemberModal.solve` (TooFewModes for ``count``).
    """
    mm = MemberModal(mech, q, pieces)
    f, X, _, R = mm.solve(count)
    platform, members = mm.shares(X)
    shapes = (mm.Jo @ X).T
    L = mech.length_scale
    key = shapes * np.where(np.arange(6) < 3, 1 / L, 1.0)
    xs = (X / mm.scale[:, None]).T
    sign = np.ones(count)
    for k in range(count):
        row = key[k] if platform[k] > 1e-9 else xs[k]
        sign[k] = np.sign(row[np.argmax(np.abs(row))]) or 1.0
    X, shapes = X * sign, shapes * sign[:, None]
    member, share = name_members(platform, members)
    masses = None if R is None else (X.T @ mm.M @ R) ** 2
    return Modes(f, shapes, mm.dq(X, sm), masses, columns, platform, member, share, pieces, None)


def frequencies(mech, q: np.ndarray, count: int, pieces: int) -> np.ndarray:
    """``(count,)`` the lowest frequencies (Hz) with ``pieces`` springs per member."""
    return MemberModal(mech, q, pieces).solve(count)[0]


class _Kernel:
    """A basis N of the kernel of a scaled constraint matrix A ``(m, n)`` by coordinate partitioning.

    A pivoted QR of A picks r well-conditioned dependent coordinates (``dep``); the others (``ind``)
    are free and N = [I; T] in (ind, dep) with T = −R₁₁⁻¹·R₁₂, so that Nᵀ·K·N costs O(n²·r), not O(n³)
    (r, the closures' rank, is small; redundant rows are harmless).
    """

    def __init__(self, A: np.ndarray) -> None:
        n = A.shape[1]
        if A.shape[0] == 0 or not np.abs(A).max() > 0:
            self.dep, self.ind, self.T = np.zeros(0, int), np.arange(n), np.zeros((0, n))
            return
        _, R, piv = scipy.linalg.qr(A, mode="economic", pivoting=True)
        d = np.abs(np.diag(R))
        r = int((d > RANK_RTOL * d[0]).sum())
        self.dep, self.ind = piv[:r], piv[r:]
        self.T = -scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:])

    def reduce(self, K: np.ndarray) -> np.ndarray:
        """Nᵀ·K·N for a symmetric K ``(n, n)``."""
        i, d, T = self.ind, self.dep, self.T
        KdI = K[np.ix_(d, i)] + K[np.ix_(d, d)] @ T
        out = K[np.ix_(i, i)] + K[np.ix_(i, d)] @ T
        return out + T.T @ KdI

    def right(self, J: np.ndarray) -> np.ndarray:
        """J·N for J ``(k, n)``."""
        return J[:, self.ind] + J[:, self.dep] @ self.T

    def expand(self, Y: np.ndarray) -> np.ndarray:
        """N·Y: the full coordinates ``(n, k)`` of kernel coordinates Y."""
        out = np.zeros((len(self.ind) + len(self.dep), Y.shape[1]))
        out[self.ind] = Y
        out[self.dep] = self.T @ Y
        return out
