"""Coarse stand-ins for large meshes while the camera moves (level of detail).

Without a GPU (Mesa's llvmpipe), drawing a 111k-vertex mesh in both views
takes about 150 ms a camera step: not fluid.  While the user turns a view,
each large mesh is drawn as a vertex-clustered copy of about 25k triangles
(VTK's ``vtkQuadricClustering``: 60 ms to build for 223k triangles, where
quadric decimation took 3 s), whose vertices take the colours of their
nearest full-mesh vertex; the full meshes come back when the drag ends.
``benchmarks/studio_fluidity.py`` measures both.  This module imports VTK
(through PyVista) but not Qt.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from scipy.spatial import cKDTree

__all__ = ["LOD_MIN_TRIANGLES", "Proxy"]

LOD_MIN_TRIANGLES = 60_000  # meshes with more triangles get a stand-in (david: 105k)
DIVISIONS = 80  # clustering grid per axis of the bounding box


class Proxy:
    """A clustered copy of a display mesh, with its point arrays copied from the full mesh.

    Parameters
    ----------
    full : pyvista.PolyData
        The mesh as displayed.
    """

    def __init__(self, full: pv.PolyData):
        from vtkmodules.vtkFiltersCore import vtkQuadricClustering

        geometry = pv.PolyData(full.points, full.faces)  # no arrays: the clustering would drop them anyway
        qc = vtkQuadricClustering()
        qc.SetInputData(geometry)
        qc.SetNumberOfDivisions(DIVISIONS, DIVISIONS, DIVISIONS)
        qc.Update()
        coarse = pv.wrap(qc.GetOutput())
        # normals once, for Gouraud shading (the point order is kept: no vertex is split)
        coarse.point_data.active_normals = np.asarray(
            coarse.compute_normals(cell_normals=False, split_vertices=False).point_data["Normals"])
        self.ids = cKDTree(np.asarray(full.points)).query(np.asarray(coarse.points))[1]  # full vertex per coarse vertex
        # one copy per displayed array, so each actor keeps its own active scalars
        self.texture = coarse.copy()
        self.error = coarse.copy()
        self.actors: dict[str, object] = {}
        self._shown: dict[str, bool] = {}

    @property
    def n_triangles(self) -> int:
        return int(self.texture.n_cells)

    def copy_from(self, texture: pv.PolyData | None = None, error: pv.PolyData | None = None) -> None:
        """Take the full meshes' current colours (``rgb``) and errors (``error``)."""
        for mine, full, name in ((self.texture, texture, "rgb"), (self.error, error, "error")):
            if full is None or name not in full.point_data:
                continue
            values = np.asarray(full.point_data[name])[self.ids]
            if name in mine.point_data and mine.point_data[name].shape == values.shape:
                mine.point_data[name][:] = values
            else:
                mine.point_data[name] = values
            mine.Modified()

    def engage(self, full_actors: dict[str, object]) -> None:
        """Show the stand-ins in place of ``full_actors`` (keys texture, error), each as visible as its full actor."""
        for key, actor in full_actors.items():
            self._shown[key] = bool(actor.GetVisibility())
            actor.SetVisibility(False)
            self.actors[key].SetVisibility(self._shown[key])

    def release(self, full_actors: dict[str, object]) -> None:
        """Bring the full actors back as they were."""
        for key, actor in full_actors.items():
            self.actors[key].SetVisibility(False)
            actor.SetVisibility(self._shown.get(key, bool(actor.GetVisibility())))
        self._shown = {}
