"""What the command line prints as data: the ``deform --json`` document (one layout for every
machine) and K_M, C_M in CLI units (D_M in mm and rad)."""

from __future__ import annotations

import numpy as np


def block_units(kind: str) -> list[list[str]]:
    """Units of the 3×3 blocks of K_M and C_M in CLI units (D_M in mm and rad)."""
    if kind == "K_M":
        return [["N/mm", "N/rad"], ["N·m/mm", "N·m/rad"]]
    return [["mm/N", "mm/(N·m)"], ["rad/N", "rad/(N·m)"]]


#: The layout of ``deform --json``, the same for every machine (README, "deform --json").
DEFORM_SCHEMA = "pmstiff.deform/1"
#: The layout of ``modes --json`` (:mod:`pmstiff.cli.modes`).
MODES_SCHEMA = "pmstiff.modes/1"
#: The layout of ``identify --json`` (:mod:`pmstiff.cli.identify`, docs/identify.md section 7).
IDENTIFY_SCHEMA = "pmstiff.identify/1"


def deform_document(machine: str, description: dict, design: dict | None, method: str, pose: dict,
                    w, D_cli, kappa: float | None, condition: float, K_cli, C_cli, extra: dict | None = None) -> dict:
    """The ``deform --json`` document: D_M and C_M in mm and rad, K_M mapping (mm, rad) to (N, N·m).

    ``description`` is ``{"name", "digest", "urdf", "yaml"}`` (the digest of both files); ``design``
    the 2UPR–2PRU's ``{"name", "digest"}`` or None; ``pose`` the task values keyed ``<name>_<unit>``;
    ``kappa`` None (``null``) for a zero wrench (``deform --gravity``: D_M is the weight alone);
    ``extra`` the optional keys of ``deform --gravity`` / ``--nonlinear`` (:mod:`pmstiff.cli.loads`).
    """
    doc = {"schema": DEFORM_SCHEMA, "machine": machine, "description": description, "design": design,
            "method": method, "pose": pose,
            "wrench": {"force_N": list(map(float, w[:3])), "moment_Nm": list(map(float, w[3:]))},
            "deformation": {"translation_mm": list(map(float, D_cli[:3])),
                            "rotation_rad": list(map(float, D_cli[3:]))},
            "kappa_per_J": None if kappa is None else float(kappa), "condition_K_M": float(condition),
            "K_M": {"matrix": np.asarray(K_cli).tolist(), "block_units": block_units("K_M")},
            "C_M": {"matrix": np.asarray(C_cli).tolist(), "block_units": block_units("C_M")}}
    return {**doc, **(extra or {})}


def matrix_lines(name: str, M: np.ndarray) -> list[str]:
    u = block_units(name)
    lines = [f"{name} (blocks: rows 1-3 {u[0][0]} | {u[0][1]}, rows 4-6 {u[1][0]} | {u[1][1]}):"]
    lines += ["  " + " ".join(f"{v:13.6e}" for v in row) for row in M]
    return lines


def deformation_lines(w, D_cli) -> list[str]:
    """The load and D_M as ``deform`` prints them (N, N·m; mm and rad)."""
    return [f"load: F = ({', '.join(f'{v:g}' for v in w[:3])}) N, M = ({', '.join(f'{v:g}' for v in w[3:])}) N·m",
            "D_M:  dx = {:.6e} mm  dy = {:.6e} mm  dz = {:.6e} mm".format(*D_cli[:3]),
            "      dtheta = {:.6e} rad  dphi = {:.6e} rad  dpsi = {:.6e} rad".format(*D_cli[3:])]


def kappa_line(kappa: float | None, condition: float) -> str:
    """``deform``'s line of κ and the balanced condition number; no κ for a zero wrench (the weight alone)."""
    if kappa is None:
        return (f"balanced cond K_M = {condition:.3g}   (no kappa: the wrench is zero, D_M is the machine's "
                "own weight alone)")
    return f"kappa = {kappa:.6g} J^-1   (balanced cond K_M = {condition:.3g})"
