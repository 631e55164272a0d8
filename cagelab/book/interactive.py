"""Chapter 5's demo: drag the handles of a variational harmonic map and watch the mesh follow.

:class:`HandleEditor` is the plain callback (a moved handle in, the deformed mesh out), so
that it can be tested without a window; :meth:`HandleEditor.show` wires it to pyvista's
sphere widgets, which are draggable in a live Jupyter session (trame backend) or a desktop
window.
"""
from __future__ import annotations

import numpy as np

__all__ = ["HandleEditor"]


class HandleEditor:
    """An interactive edit: handles, their current targets, and the last frame's rotations.

    Parameters
    ----------
    vhm : module
        Chapter 5's module (``cagelab.book.course.chapter("vhm")``: the reference, or your
        own code in your copy of the course).
    state : dict
        From ``vhm.precompute``: the handles' rest positions are ``state["handles"]`` (h, 3).
    phi, psi : (n, m), (n, t) float64
        Chapter 4's coordinates of the mesh vertices.
    iterations : int
        Alternations per frame; each frame starts from the previous frame's rotations.
    """

    def __init__(self, vhm, state, phi, psi, iterations=5):
        self.vhm, self.state, self.iterations = vhm, state, int(iterations)
        self.phi, self.psi = np.asarray(phi, dtype=np.float64), np.asarray(psi, dtype=np.float64)
        self.reset()

    def reset(self):
        """Back to the rest pose: targets at the handles, rotations the identity.

        Returns
        -------
        V : (n, 3) float64
            The mesh at rest (the identity map).
        """
        self.targets = np.array(self.state["handles"], dtype=np.float64)
        self.rotations = None
        return self.frame()

    def frame(self):
        """Solve for the current targets (warm-started) and deform the mesh.

        Returns
        -------
        V : (n, 3) float64
        """
        A, B, _ = self.vhm.solve(self.state, self.targets, iterations=self.iterations,
                                 rotations=self.rotations)
        self.rotations = self.vhm.rotations_of(self.state, A, B)
        return self.vhm.deform(self.phi, self.psi, A, B)

    def move(self, index, position):
        """Move handle ``index`` to ``position`` (3,); return the new mesh vertices (n, 3)."""
        position = np.asarray(position, dtype=np.float64)
        if position.shape != (3,) or not np.isfinite(position).all():
            raise ValueError(f"a handle position must be 3 finite numbers, got {position!r}")
        if not 0 <= index < len(self.targets):
            raise IndexError(f"handle {index} does not exist: there are {len(self.targets)}")
        self.targets[index] = position
        return self.frame()

    def show(self, V_mesh, F_mesh, radius=None, **plotter_kwargs):
        """A window (or a trame view in Jupyter) with one draggable sphere per handle.

        Parameters
        ----------
        V_mesh : (n, 3), F_mesh : (k, 3)
            The mesh whose vertices ``phi``, ``psi`` were computed for.
        radius : float, optional
            The spheres' radius (default 2% of the mesh's size).

        Returns
        -------
        pl : pyvista.Plotter (call ``pl.show()``)
        """
        import pyvista as pv

        from cagelab.book.plotting import to_polydata

        mesh = to_polydata(self.reset(), F_mesh)
        radius = radius or 0.02 * float(np.linalg.norm(np.ptp(np.asarray(V_mesh), axis=0)))
        pl = pv.Plotter(**plotter_kwargs)
        pl.add_mesh(mesh, color="tan")

        def callback(centre, index):
            # With several centres pyvista passes the widget's index; with one, none.
            mesh.points = self.move(index, centre)

        centres = [tuple(c) for c in self.targets]
        if len(centres) == 1:
            pl.add_sphere_widget(lambda c: callback(c, 0), center=centres[0], radius=radius,
                                 color="royalblue", test_callback=False)
        else:
            pl.add_sphere_widget(callback, center=centres, radius=radius,
                                 color=["royalblue"] * len(centres), test_callback=False)
        return pl
