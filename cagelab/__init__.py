"""cagelab: the library of the cage-deformation course (meshes and cages, checks,
plotting and the course tooling)."""
from cagelab.geometry.validate import CageError, as_cage, as_points, cage_scale, signed_volume
from cagelab.geometry.shapes import (box_cage, grid_box_cage, icosphere_cage, icosphere_inradius, l_cage,
                            notched_box_cage, tetrahedron_cage)
from cagelab.geometry.inside import check_encloses, mesh_intersections, self_intersections, winding_number
from cagelab.geometry.meshes import (MeshError, list_cages, list_meshes, load_cage, load_mesh, read_mesh,
                            write_mesh)

__all__ = ["CageError", "as_cage", "as_points", "cage_scale", "signed_volume",
           "box_cage", "grid_box_cage", "l_cage", "notched_box_cage", "tetrahedron_cage",
           "icosphere_cage", "icosphere_inradius",
           "winding_number", "check_encloses", "self_intersections", "mesh_intersections",
           "MeshError", "list_meshes", "load_mesh", "list_cages", "load_cage",
           "read_mesh", "write_mesh"]
