"""Writing a κ map (an :class:`~pmstiff.machines.upr_pru.workspace.OrientationGrid`) to a file.

The extension decides: ``.png``, ``.pdf``, ``.svg`` give the figure; ``.csv``,
``.npz``, ``.nc`` the data, in the CLI's units: β and γ in degrees, κ in J⁻¹,
the reachable and singular masks, the balanced condition number of K_M, the
height (mm) and the load (N, N·m). ``.nc`` (netCDF) needs xarray with netCDF4
or h5netcdf (``pip install pmstiff[explore]``). Files are written to a temporary
name in the target folder and renamed, so they are complete or absent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import InputError
from . import plots
from .outputs import FIGURE_EXTENSIONS as FIGURE_SUFFIXES
from .outputs import MAP_DATA_EXTENSIONS as DATA_SUFFIXES


def check_suffix(path: str | Path) -> str:
    """The lower-case suffix of ``path`` if it is one :func:`write_map` writes.

    Raises:
        InputError: no suffix or an unknown one.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_SUFFIXES + DATA_SUFFIXES:
        raise InputError(f"--out {str(path)!r}: expected a file name ending in one of "
                         f"{', '.join(FIGURE_SUFFIXES + DATA_SUFFIXES)}")
    return suffix


def grid_dataset(grid):
    """The map as an ``xarray.Dataset`` on coordinates ``beta_deg``, ``gamma_deg``.

    Raises:
        ImportError: xarray is not installed (with the install hint).
    """
    try:
        import xarray as xr  # deferred: xarray (extra)
    except ImportError as exc:  # pragma: no cover - the explore extra is installed in CI
        raise ImportError("netCDF export needs xarray: pip install 'pmstiff[explore]'") from exc
    dims = ("beta_deg", "gamma_deg")
    return xr.Dataset(
        {"kappa": (dims, grid.kappa, {"units": "J-1", "long_name": "stiffness index (paper Eq. 22)"}),
         "reachable": (dims, grid.reachable.astype(np.int8), {"long_name": "every limb reaches (1/0)"}),
         "singular": (dims, grid.singular.astype(np.int8),
                      {"long_name": "singular: a PRU link parallel to x within half a step, or "
                                    "cond2(S K_M S) above the threshold (1/0)"}),
         "condition": (dims, grid.condition, {"long_name": "balanced condition number of K_M"})},
        coords={"beta_deg": ("beta_deg", grid.beta_deg, {"units": "deg"}),
                "gamma_deg": ("gamma_deg", grid.gamma_deg, {"units": "deg"})},
        attrs={"z_mm": 1e3 * grid.z, "wrench_N_Nm": grid.wrench.tolist(), "method": grid.method,
               "singular_beta_deg": np.degrees(grid.singular_beta).tolist(),
               "note": "kappa is NaN where the pose is out of reach or singular (see the masks)"})


def _write_csv(grid, f) -> None:
    B, G = np.meshgrid(grid.beta_deg, grid.gamma_deg, indexing="ij")
    f.write(f"# kappa map at z = {1e3 * grid.z:g} mm, W_M = {grid.wrench.tolist()} (N, N·m), "
            f"method {grid.method}; kappa is nan where out of reach or singular\n")
    f.write("beta_deg,gamma_deg,kappa_per_J,reachable,singular,condition\n")
    cols = np.column_stack([B.ravel(), G.ravel(), grid.kappa.ravel(), grid.reachable.ravel(),
                            grid.singular.ravel(), grid.condition.ravel()])
    np.savetxt(f, cols, delimiter=",", fmt=["%.10g", "%.10g", "%.17g", "%d", "%d", "%.6g"])


def write_map(grid, path: str | Path, title: str | None = None) -> Path:
    """Write the map to ``path``, figure or data by its suffix; returns the path.

    Raises:
        InputError: unknown suffix, or the folder does not exist.
    """
    suffix = check_suffix(path)

    def write(tmp: Path) -> None:
        if suffix in FIGURE_SUFFIXES:
            plots.kappa_map(grid, tmp, title)
        elif suffix == ".csv":
            with open(tmp, "w", encoding="utf-8") as f:
                _write_csv(grid, f)
        elif suffix == ".npz":
            with open(tmp, "wb") as f:
                np.savez(f, beta_deg=grid.beta_deg, gamma_deg=grid.gamma_deg, kappa_per_J=grid.kappa,
                         reachable=grid.reachable, singular=grid.singular, condition=grid.condition,
                         z_mm=1e3 * grid.z, wrench_N_Nm=grid.wrench)
        else:
            grid_dataset(grid).to_netcdf(tmp)
    with atomic_path(path) as tmp:
        write(tmp)
    return Path(path)
