"""Finite elements for the flexible links (seed section 3.1; docs/models/flexible.md).

* :mod:`.element`: the planar beam element (axial linear, transverse quintic Hermite; seed eqs. 16-28):
  shape functions, mass with rotary inertia, stiffness, the moving-frame terms of the rigid-body motion,
  geometric (axial-force) stiffness, point masses, loads, and the transformation to global coordinates.
* :mod:`.mesh`: straight line meshes of one link, DOF numbering, boundary conditions.
* :mod:`.assembly`: generic assembly, constrained DOFs, statics and natural frequencies (seed eq. 30).
* :mod:`.reduction`: Craig-Bampton reduction of a link (boundary DOFs, static constraint modes, fixed-interface
  modes, static modes of distributed loads).
"""

from .assembly import (
    Assembler,
    LinkMatrices,
    Modes,
    RotatedForm,
    RotatedVector,
    assemble_matrix,
    assemble_vector,
    expand,
    link_geometric_moments,
    link_matrices,
    natural_frequencies,
    reduce_matrix,
    reduce_vector,
    solve_static,
)
from .element import (
    BeamElement,
    ElementMatrices,
    RigidMotionTerms,
    element_matrices,
    element_matrices_from_arrays,
    gauss_legendre,
    geometric_stiffness_moments,
    load_vector,
    point_geometric_stiffness,
    point_load_vector,
    point_map,
    point_mass_matrices,
    shape_functions,
    slope_row,
    to_global_matrix,
    to_global_vector,
    transformation,
    transformation_derivative,
)
from .mesh import BOUNDARY_CONDITIONS, DofConstraints, LineMesh, Station
from .reduction import CraigBampton, craig_bampton

__all__ = [
    "BOUNDARY_CONDITIONS",
    "Assembler",
    "BeamElement",
    "CraigBampton",
    "DofConstraints",
    "ElementMatrices",
    "LineMesh",
    "LinkMatrices",
    "Modes",
    "RigidMotionTerms",
    "RotatedForm",
    "RotatedVector",
    "Station",
    "assemble_matrix",
    "assemble_vector",
    "craig_bampton",
    "element_matrices",
    "element_matrices_from_arrays",
    "expand",
    "gauss_legendre",
    "geometric_stiffness_moments",
    "link_geometric_moments",
    "link_matrices",
    "load_vector",
    "natural_frequencies",
    "point_geometric_stiffness",
    "point_load_vector",
    "point_map",
    "point_mass_matrices",
    "reduce_matrix",
    "reduce_vector",
    "shape_functions",
    "slope_row",
    "solve_static",
    "to_global_matrix",
    "to_global_vector",
    "transformation",
    "transformation_derivative",
]
