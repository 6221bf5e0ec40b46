"""Machines, poses, loads and plants for the identification tests (tests/identification, tests/fea)."""

from __future__ import annotations

import numpy as np

from pmstiff import gallery
from pmstiff.core.description.sidecar import load_yaml
from pmstiff.core.mechanism import Mechanism
from pmstiff.identification import records
from pmstiff.identification.fit import observation
from pmstiff.identification.parameters import fitted_yaml, parse_parameters

INF = float("inf")
#: 3-RPS R-joint bearings (joint frame: x the R axis, z along the leg): x, y, z (N/m), rx (the joint's own
#: motion, rigid here), ry (tilt, loaded by the transverse force at the S centre), rz (about the leg: unloaded).
BEARING = [2.0e8, 2.0e8, 5.0e8, INF, 1.0e6, 1.0e4]
TARGETS_6UPS = np.array([[0.8, 0.0, 0.0], [-0.4, 0.7, 0.0], [-0.4, -0.7, 0.1]])
TARGETS_3RPS = np.array([[0.2, 0.0, 0.0], [-0.1, 0.17, 0.0], [-0.1, -0.17, 0.05]])


def six_ups(k: float = 5.0e7) -> Mechanism:
    return gallery.build("6-ups", actuator_stiffness=k)


def three_rps(bearings: bool = True, k: float = 1.0e7) -> Mechanism:
    """The gallery 3-RPS with compliant actuators and (``bearings``) R-joint bearings (BEARING)."""
    m = gallery.build("3-rps", actuator_stiffness=k)
    if not bearings:
        return m
    import yaml
    data = load_yaml(m.description.yaml_text, "3-rps")
    data["elastic"]["joints"] = {f"leg{i}_r": {"stiffness": list(BEARING)} for i in (1, 2, 3)}
    return Mechanism.from_texts(m.description.urdf_text, yaml.safe_dump(data, sort_keys=False), source="3-rps+bearings")


def poses(m, n: int, rng) -> dict:
    """``n`` random task poses around home (6-UPS: ±0.3 m, ±0.1 rad at z 1.8–2.2 m; 3-RPS: z 0.6–0.7 m, ±0.1 rad)."""
    if len(m.task_coordinates) == 6:
        u = lambda a, b: rng.uniform(a, b, n)
        return dict(x=u(-.3, .3), y=u(-.3, .3), z=u(1.8, 2.2), rx=u(-.1, .1), ry=u(-.1, .1), rz=u(-.1, .1))
    return dict(z=rng.uniform(0.6, 0.7, n), rx=rng.uniform(-.1, .1, n), ry=rng.uniform(-.1, .1, n))


#: 3-RPS loads: even records load the legs axially (fz, mx, my), odd ones across (fx, fy, mz); random
#: wrenches alone move the targets almost only across, where the actuators hardly show.
AXIAL = np.array([[0.0, 0, 1, 1, 1, 0], [1.0, 1, 0, 0, 0, 1]])


def loaded_records(m, task: dict, targets, rng, peak: float = 1.0e-3, masks=None):
    """Records at ``task`` with random wrenches (components ``masks[i % len(masks)]``) scaled per record so
    that the largest target moves ``peak`` (m) on the described machine."""
    rec = records(m, task=task, wrench=np.zeros(6), targets=targets)
    N = len(rec)
    w = rng.normal(size=(N, 6)) * np.array([1.0, 1.0, 1.0, 0.3, 0.3, 0.3]) * 1e4
    if masks is not None:
        w *= np.asarray(masks)[np.arange(N) % len(masks)]
    D = m.deformation(rec.q, w)
    y = np.einsum("nrj,nj->nr", observation(m, rec.q, rec), D).reshape(N, -1, 3)
    w *= (peak / np.linalg.norm(y, axis=-1).max(-1))[:, None]
    return records(m, q=rec.q, wrench=w, targets=targets)


def true_machine(m, names, values) -> Mechanism:
    """``m`` with the parameters ``names`` set to ``values`` (SI), through its YAML text."""
    return Mechanism.from_texts(m.description.urdf_text, fitted_yaml(m, parse_parameters(m, names), values),
                                source="true")


def target_motion(m, rec, D, finite: bool = False) -> np.ndarray:
    """``(N, T, 3)`` target displacements (base axes) of platform deflections ``D`` ``(N, 6)``: δt + δθ × (R·r),
    with R from Pinocchio's placement of the platform frame; ``finite``: D's rotation part is a rotation vector
    θ (a nonlinear model's), and a target moves by t + (exp(θ) − I)·R·r (exp by scipy)."""
    from scipy.spatial.transform import Rotation
    out = np.empty(rec.targets.shape)
    for i, q in enumerate(rec.q):
        R = m.placement(q, m.platform_frame).rotation
        turn = Rotation.from_rotvec(D[i, 3:]).as_matrix() - np.eye(3)
        for t, r in enumerate(rec.targets[i]):
            out[i, t] = D[i, :3] + (turn @ R @ r if finite else np.cross(D[i, 3:], R @ r))
    return out
