"""Beam properties of an arbitrary polygonal section, by finite elements (``sectionproperties``).

A section the closed forms do not cover (a machined profile, an extrusion, an I or a channel)
is written as a polygon in the section's own axes (y, z), with optional polygonal holes:

```yaml
sections:
  profile: {shape: polygon, points: [[0.0, 0.0], [0.06, 0.0], [0.06, 0.04], [0.0, 0.04]],
            holes: [[[0.01, 0.01], [0.05, 0.01], [0.05, 0.03], [0.01, 0.03]]]}
```

``sectionproperties`` meshes it and solves the St Venant warping problem: area A, second
moments about the centroid, the torsion constant J, the shear areas (shear coefficients
k = A_s/A) and the shear centre. The member's line runs through the centroid, so where the
polygon's origin sits does not matter. Its y, z axes must be principal (I_yz = 0): otherwise
the bending directions couple, which the 6-term Timoshenko compliance does not model, and the
error names the principal angle to turn the points by. The offset of the shear centre from the
centroid (torsion–bending coupling of an unsymmetric section) is reported, not modelled.

The shear coefficients depend on Poisson's ratio (the warping solution of the shear problem):
at ν = 0 they are 6/7 for a circle and 5/6 for a rectangle, like Cowper's; for ν > 0 they are
somewhat lower than Cowper's (0.851 against 0.886 for a circle at ν = 0.3).

Install with ``pip install 'pmstiff[sections]'``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from .section import Section

_HINT = "polygon sections need sectionproperties: pip install 'pmstiff[sections]'"
#: |I_yz| above this fraction of (I_y + I_z) means the axes are not principal.
PRINCIPAL_TOLERANCE = 1e-6
POLYGON_KEYS = {"shape", "points", "holes", "mesh_size", "shear_coefficient"}


@dataclass(frozen=True)
class PolygonSection:
    """Properties of a polygonal section in its own axes (SI).

    Attributes:
        A: area (m²).
        Iy, Iz: second moments about the centroidal y and z axes, ∫z²dA and ∫y²dA (m⁴).
        Iyz: product of inertia ∫yz dA about the centroid (m⁴).
        J: St Venant torsion constant (m⁴).
        ky, kz: shear coefficients A_s/A for shear along y and along z.
        centroid: (y, z) of the centroid in the points' coordinates (m).
        shear_centre: (y, z) of the shear centre (m).
        principal_angle: the angle a (rad, in (−π/4, π/4], y towards z) to turn the points by
            about the centroid for principal axes: tan 2a = 2·I_yz/(I_y − I_z).
        nu: Poisson's ratio used for the shear solution.
    """

    A: float
    Iy: float
    Iz: float
    Iyz: float
    J: float
    ky: float
    kz: float
    centroid: tuple[float, float]
    shear_centre: tuple[float, float]
    principal_angle: float
    nu: float

    def explicit(self, shear_coefficient: float | None = None) -> dict:
        """The ``shape: explicit`` section of docs/format.md 3.2 with these values.

        Raises:
            InputError: the y, z axes are not principal (names the principal angle).
        """
        if abs(self.Iyz) > PRINCIPAL_TOLERANCE * (self.Iy + self.Iz):
            raise InputError(
                f"polygon section with Iyz = {self.Iyz:.4g} m^4 (Iy = {self.Iy:.4g}, "
                f"Iz = {self.Iz:.4g}): expected principal axes (Iyz = 0); turn the points by "
                f"{math.degrees(self.principal_angle):.4g} deg (y towards z) about the centroid and set the "
                "member's section_y along the new y axis")
        ky = self.ky if shear_coefficient is None else float(shear_coefficient)
        kz = self.kz if shear_coefficient is None else float(shear_coefficient)
        return {"shape": "explicit", "A": self.A, "Iy": self.Iy, "Iz": self.Iz, "J": self.J,
                "ky": ky, "kz": kz}


def _ring(name: str, pts) -> list[tuple[float, float]]:
    try:
        a = np.asarray(pts, float)
    except (TypeError, ValueError):
        raise InputError(f"polygon {name} = {pts!r}: expected a list of [y, z] pairs (m)") from None
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 3 or not np.isfinite(a).all():
        raise InputError(f"polygon {name} of shape {a.shape}: expected at least 3 finite "
                         "[y, z] pairs (m)")
    return [(float(y), float(z)) for y, z in a]


def polygon_section(points, holes=(), nu: float = 0.3,
                    mesh_size: float | None = None) -> PolygonSection:
    """Section properties of a polygon with holes, by ``sectionproperties``.

    Args:
        points: ``(n, 2)`` outline vertices (y, z) in m, n ≥ 3, either orientation.
        holes: a list of ``(m, 2)`` hole outlines inside it.
        nu: Poisson's ratio of the material (enters the shear coefficients only).
        mesh_size: largest triangle area (m²); default A/400 (J within about 1e-4 of the
            converged value; a polygonal circle is short of πd⁴/32 by its own area deficit).

    Returns:
        :class:`PolygonSection`.

    Raises:
        InputError: bad vertices, a self-intersecting outline, a hole outside it, or ν out of
            (−1, 0.5).
        ImportError: ``sectionproperties`` is not installed (with the install hint).
    """
    outline = _ring("points", points)
    hole_rings = [_ring(f"holes[{k}]", h) for k, h in enumerate(holes or ())]
    if not isinstance(nu, (int, float)) or not -1 < nu < 0.5:
        raise InputError(f"nu = {nu!r}: expected -1 < nu < 0.5")
    try:
        from sectionproperties.analysis.section import Section  # deferred: sectionproperties (extra)
        from sectionproperties.pre.geometry import Geometry  # deferred: sectionproperties (extra)
        from sectionproperties.pre.pre import Material  # deferred: sectionproperties (extra)
        from shapely import Polygon  # deferred: shapely (sections extra)
    except ImportError as exc:
        raise ImportError(f"{_HINT} ({exc})") from exc
    poly = Polygon(outline, hole_rings)
    if not poly.is_valid or poly.area <= 0:
        raise InputError(f"polygon section points {outline} with holes {hole_rings}: expected a "
                         "simple outline with holes inside it (shapely says it is not valid)")
    if mesh_size is None:
        mesh_size = poly.area / 400
    elif not mesh_size > 0:
        raise InputError(f"mesh_size = {mesh_size!r}: expected a triangle area > 0 (m^2)")
    # Unit modulus: the properties come out geometric (E·A with E = 1 is A).
    mat = Material("pmstiff", elastic_modulus=1.0, poissons_ratio=float(nu), yield_strength=1.0,
                   density=1.0, color="grey")
    geom = Geometry(poly, material=mat)
    geom.create_mesh(mesh_sizes=[float(mesh_size)])
    sec = Section(geom)
    sec.calculate_geometric_properties()
    sec.calculate_warping_properties()
    # sectionproperties' (x, y) are the section's (y, z): its ixx = ∫y_sp² = ∫z² = Iy.
    A = float(sec.get_ea())
    ixx, iyy, ixy = (float(v) for v in sec.get_eic())
    asx, asy = (float(v) for v in sec.get_eas())
    cx, cy = (float(v) for v in sec.get_c())
    sx, sy = (float(v) for v in sec.get_sc())
    # Turning the points by a gives I_y'z' = I_yz·cos 2a + (I_z − I_y)/2·sin 2a (I_y = ∫z²).
    phi = 0.5 * math.atan2(2 * ixy, ixx - iyy) if abs(ixy) > 0 else 0.0
    if phi > math.pi / 4:
        phi -= math.pi / 2
    elif phi <= -math.pi / 4:
        phi += math.pi / 2
    return PolygonSection(A=A, Iy=ixx, Iz=iyy, Iyz=ixy, J=float(sec.get_ej()), ky=asx / A,
                          kz=asy / A, centroid=(cx, cy), shear_centre=(sx, sy),
                          principal_angle=phi, nu=float(nu))


def explicit_from_polygon(spec: dict, nu: float = 0.3) -> dict:
    """A ``shape: polygon`` section mapping → the ``shape: explicit`` mapping (docs/format.md 3.2).

    The hook for a section parser: ``if spec["shape"] == "polygon": spec =
    explicit_from_polygon(spec, nu)``, then parse it as an explicit section.

    Args:
        spec: ``{shape: polygon, points: [[y, z], ...], holes: [...], mesh_size: m²,
            shear_coefficient: k}`` (the last three optional).
        nu: the member material's Poisson's ratio.

    Raises:
        InputError: unknown keys, missing points, or the errors of :func:`polygon_section`.
    """
    if not isinstance(spec, dict) or spec.get("shape") != "polygon":
        raise InputError(f"section {spec!r}: expected a mapping with shape: polygon")
    unknown = sorted(set(spec) - POLYGON_KEYS)
    if unknown:
        raise InputError(f"polygon section has unknown key(s) {unknown}: expected some of "
                         f"{sorted(POLYGON_KEYS)}")
    if "points" not in spec:
        raise InputError("polygon section without points: expected points: [[y, z], ...] (m)")
    props = polygon_section(spec["points"], spec.get("holes", ()), nu=nu,
                            mesh_size=spec.get("mesh_size"))
    return props.explicit(spec.get("shear_coefficient"))


def _key(ring) -> tuple:
    return tuple((float(y), float(z)) for y, z in ring)


@functools.lru_cache(maxsize=64)
def _cached(points: tuple, holes: tuple, nu: float, mesh_size) -> PolygonSection:
    return polygon_section(points, holes, nu=nu, mesh_size=mesh_size)


@dataclass(frozen=True)
class PolygonBeamSection(Section):
    """A polygonal :class:`~pmstiff.core.elasticity.elastic.Section`: ``dims`` holds the points, holes and
    mesh size; without given ``ky``/``kz`` the shear coefficients come from the warping solution
    at the member's ν (solved once per ν)."""

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        if self.ky is not None and self.kz is not None:
            return (self.ky, self.kz)
        d = dict(self.dims)
        p = _cached(d["points"], d["holes"], float(nu), d["mesh_size"])
        return (p.ky, p.kz)


def section_from_polygon(spec: dict, where: str = "polygon section") -> PolygonBeamSection:
    """A ``shape: polygon`` mapping as the engine's :class:`pmstiff.core.elasticity.elastic.Section`.

    The hook for :func:`pmstiff.core.elasticity.elastic.make_section`:
    ``if spec.get("shape") == "polygon": return section_from_polygon(spec, where)``.
    Area, inertias and J come from one ``sectionproperties`` run; the shear coefficients,
    which depend on the material's ν, are solved when the member asks for them
    (``shear_coefficients(nu)``), unless ``shear_coefficient`` is given.

    Raises:
        InputError: as :func:`explicit_from_polygon`, the message starting with ``where``.
    """
    try:
        if not isinstance(spec, dict) or spec.get("shape") != "polygon":
            raise InputError(f"got {spec!r}; expected a mapping with shape: polygon")
        unknown = sorted(set(spec) - POLYGON_KEYS)
        if unknown:
            raise InputError(f"unknown key(s) {unknown}; expected some of {sorted(POLYGON_KEYS)}")
        if "points" not in spec:
            raise InputError("no points; expected points: [[y, z], ...] (m)")
        points = _key(_ring("points", spec["points"]))
        holes = tuple(_key(_ring(f"holes[{k}]", h)) for k, h in enumerate(spec.get("holes") or ()))
        mesh = spec.get("mesh_size")
        if mesh is not None and not (isinstance(mesh, (int, float)) and mesh > 0):
            raise InputError(f"mesh_size = {mesh!r}: expected a triangle area > 0 (m^2)")
        mesh = None if mesh is None else float(mesh)
        k = spec.get("shear_coefficient")
        if k is not None and not (isinstance(k, (int, float)) and 0 < k <= 1):
            raise InputError(f"shear_coefficient = {k!r}: expected 0 < k <= 1")
        explicit = _cached(points, holes, 0.3, mesh).explicit(None if k is None else float(k))
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    given = None if k is None else float(k)
    dims = (("points", points), ("holes", holes), ("mesh_size", mesh))
    return PolygonBeamSection("polygon", explicit["A"], explicit["Iy"], explicit["Iz"], explicit["J"],
                              given, given, dims)
