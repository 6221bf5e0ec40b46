"""A uniform beam cross-section: its constants and the shape's default shear coefficients."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Section:
    """A uniform cross-section: area A (m²), second moments Iy, Iz and torsion constant J (m⁴).

    ``ky``, ``kz`` are the shear coefficients (shear area kA along section y, z); ``None``
    means the shape's default, which depends on ν (:meth:`shear_coefficients`).
    ``dims`` keeps the shape's defining sizes (m), e.g. ``(("d", 0.05),)``.
    """

    shape: str
    A: float
    Iy: float
    Iz: float
    J: float
    ky: float | None = None
    kz: float | None = None
    dims: tuple = ()

    @property
    def round(self) -> bool:
        """True when every direction normal to the axis is principal (Iy = Iz, ky = kz)."""
        return self.shape in ("solid_circle", "hollow_circle")

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """(ky, kz) for Poisson ratio ``nu``: the given values, else the shape's default."""
        d = dict(self.dims)
        if self.shape in ("solid_circle", "hollow_circle"):
            # Cowper (1966) for a hollow circle, m = d_inner/d; m = 0 is the solid circle.
            m2 = (d.get("d_inner", 0.0) / d["d"]) ** 2
            k = 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)
            default = (k, k)
        elif self.shape == "solid_rectangle":
            k = 10 * (1 + nu) / (12 + 11 * nu)
            default = (k, k)
        elif self.shape == "hollow_rectangle":
            # Shear along y is carried by the two walls parallel to y (length b), along z by those of length h.
            default = (min(1.0, 2 * d["t"] * d["b"] / self.A), min(1.0, 2 * d["t"] * d["h"] / self.A))
        else:
            default = (1.0, 1.0)
        return (default[0] if self.ky is None else self.ky, default[1] if self.kz is None else self.kz)
