"""cagelab: the library of the cage-deformation course (meshes and cages, checks,
plotting and the course tooling)."""
from cagelab.validate import CageError, as_cage, as_points, cage_scale, signed_volume
from cagelab.shapes import box_cage, grid_box_cage, l_cage, notched_box_cage, tetrahedron_cage

__all__ = ["CageError", "as_cage", "as_points", "cage_scale", "signed_volume",
           "box_cage", "grid_box_cage", "l_cage", "notched_box_cage", "tetrahedron_cage"]
