"""Geometry of the hyperbolic plane (and of the flat plane and the unit sphere).

* :mod:`~fabkit.hyperbolic.models`: Poincaré disk, half-plane, Klein disk,
  hyperboloid; exact distances and conversions;
* :mod:`~fabkit.hyperbolic.distance`: :func:`distance` over the mesh model
  names, and the quotient distance for periodic surfaces.
"""

from fabkit.hyperbolic.distance import (
    MODEL_CURVATURE,
    distance,
    euclidean_distance,
    quotient_distance,
    sphere_stereographic_distance,
)
from fabkit.hyperbolic.models import (
    as_complex,
    halfplane_distance,
    halfplane_to_hyperboloid,
    halfplane_to_poincare,
    hyperboloid_distance,
    hyperboloid_to_halfplane,
    hyperboloid_to_poincare,
    klein_distance,
    klein_to_poincare,
    like_input,
    minkowski_dot,
    poincare_distance,
    poincare_to_halfplane,
    poincare_to_hyperboloid,
    poincare_to_klein,
)
from fabkit.hyperbolic.isometries import (
    CAYLEY,
    Mobius,
    disk_isometry,
    disk_rotation,
    disk_translation,
    halfplane_dilation,
    halfplane_isometry,
    halfplane_translation,
    random_disk_isometry,
    random_halfplane_isometry,
    recentre,
)
from fabkit.hyperbolic.curves import (
    FERMI_MODEL,
    circle_points,
    fermi_point,
    fermi_to_halfplane,
    fermi_to_sphere,
    fermi_to_poincare,
    geodesic_arc,
    geodesic_frame,
    geodesic_point,
    halfplane_to_fermi,
    horocycle_points,
    hypercycle_points,
    polyline_length,
)
from fabkit.hyperbolic.areas import (
    band_area,
    circle_length,
    disk_area,
    equidistant_factor,
    equilateral_triangle_area,
    horocyclic_band_area,
    stereographic_to_sphere,
    triangle_area,
)
from fabkit.hyperbolic.surfaces3d import exact_embedding, plane, sphere, tractricoid
