"""The two 3D views and what they draw: meshes, colours, textures, landmarks, stand-ins.

VTK is touched here (and in :mod:`app.drag`, :mod:`app.lod`), on the GUI
thread only.  Each side has up to three actors over the same mesh:

- ``texture``: per-vertex RGB (the source's colours; on the target, pulled
  back through the map);
- ``image``: the mesh with per-corner texture coordinates and an image
  (:mod:`icskm_core.texture`), shown in place of ``texture`` when the texture
  is an image;
- ``scalar``: one value per vertex through a colour map (quality, error,
  symmetry distance).

Per frame the arrays of the actors already shown are overwritten in place and
the target view renders once (no actor is re-added).
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pyvista as pv
from pyvistaqt import QtInteractor

from icskm_core import texture as tex

from .colours import SCALE, source_texture
from .lod import LOD_MIN_TRIANGLES, Proxy

log = logging.getLogger(__name__)

SIDES = ("source", "target")
SOFTWARE_GL = ("llvmpipe", "softpipe", "swrast", "OSMesa", "SwiftShader")
# seconds: a run's updates draw a large target's stand-in when one full frame takes longer (a GPU draws david
# in 1-3 ms; Mesa's llvmpipe on the 2-core VM in about 27 ms, 45-65 ms per update with the colours)
RUN_FRAME_BUDGET = 0.015


def software_renderer(view) -> bool:
    """Whether a view renders through a software OpenGL (Mesa llvmpipe and the like)."""
    caps = view.ren_win.ReportCapabilities() or ""
    renderer = next((line for line in caps.splitlines() if "renderer string" in line), "")
    return any(name.lower() in renderer.lower() for name in SOFTWARE_GL)


def display_poly(mesh) -> pv.PolyData:
    """The mesh as VTK sees it, with its vertex normals given.

    Without normals, smooth shading makes VTK recompute them on every change
    of a colour array: 45 ms of each per-iteration update of david12 under
    llvmpipe, against 5 ms with them (``benchmarks/studio_latency.py``).
    The meshes are added with Gouraud interpolation rather than PyVista's
    ``smooth_shading``, whose normals filter would still run on every change
    (2.5 ms a frame on david12, same pixels).
    """
    faces = np.hstack([np.full((mesh.n_faces, 1), 3), mesh.F]).ravel()
    poly = pv.PolyData(np.asarray(mesh.V, float), faces)
    poly.point_data.active_normals = np.asarray(mesh.vertex_normals, float)
    return poly


def corner_poly(mesh) -> pv.PolyData:
    """The mesh with every triangle's corners as points of their own (3 per face), so that each corner
    can carry its own texture coordinates (a seam, or a wrap of a cylindrical projection)."""
    F = np.asarray(mesh.F)
    pts = np.asarray(mesh.V, float)[F].reshape(-1, 3)
    faces = np.hstack([np.full((len(F), 1), 3), np.arange(3 * len(F)).reshape(-1, 3)]).ravel()
    poly = pv.PolyData(pts, faces)
    poly.point_data.active_normals = np.asarray(mesh.vertex_normals, float)[F].reshape(-1, 3)
    poly.active_texture_coordinates = np.zeros((3 * len(F), 2))
    return poly


class ViewPair:
    """The source and target views of a :class:`app.model.Session`."""

    def __init__(self, parent, session):
        self.session = session
        # no auto_update: pyvistaqt's default re-renders each view 5 times a second whatever changed, which
        # under a software renderer held the GUI thread 200-600 ms at a time; every change here renders itself
        self.source = QtInteractor(parent, auto_update=False)
        self.target = QtInteractor(parent, auto_update=False)
        self.polys: dict[str, dict[str, pv.PolyData]] = {}
        self.actors: dict[str, dict[str, object]] = {}
        self.proxies: dict[str, Proxy] = {}  # coarse stand-ins of large meshes while a camera moves (app.lod)
        self._lod_reasons: set[str] = set()  # why the stand-ins are drawn now (camera, run)
        self.image: np.ndarray | None = None
        self._source_rgb = np.zeros((0, 3), np.uint8)
        self._range: dict[str, tuple] = {}
        self.updates = 0
        self.update_seconds: list[float] = []
        self.update_started: list[float] = []  # perf_counter at the start of each update (latency benchmark)
        self.run_stand_in = None  # the last run's updates drew the target's stand-in: why (full frame ms) and size
        self._image_stale = False  # the target's texture coordinates lag the map (a stand-in was drawn instead)
        self.closed = False

    @property
    def uv_x(self) -> np.ndarray | None:
        """The source's texture coordinates of the image texture shown (the session keeps them)."""
        return self.session.texture_uv if self.image is not None else None

    def view(self, side: str) -> QtInteractor:
        return self.source if side == "source" else self.target

    def both(self):
        return ((side, self.view(side)) for side in SIDES)

    def render(self):
        for _, v in self.both():
            v.render()

    def poly(self, side: str, key: str = "texture") -> pv.PolyData | None:
        return self.polys.get(side, {}).get(key)

    # ------------------------------------------------------------- meshes
    def show(self, side: str) -> None:
        """Draw a side's mesh afresh (a mesh loaded, or the target back after the symmetry view)."""
        mesh = getattr(self.session, side)
        view = self.view(side)
        view.clear_actors()
        rgb = display_poly(mesh)
        if side == "source":
            self._source_rgb = source_texture(mesh)
            rgb.point_data["rgb"] = self._source_rgb
        else:
            rgb.point_data["rgb"] = np.full((mesh.n_vertices, 3), 200, np.uint8)
        scalar = display_poly(mesh)
        scalar.point_data["error"] = np.zeros(mesh.n_vertices)
        self.polys[side] = {"texture": rgb, "scalar": scalar}
        a = {"texture": view.add_mesh(rgb, scalars="rgb", rgb=True, interpolation="gouraud", name="mesh"),
             "scalar": view.add_mesh(scalar, scalars="error", clim=SCALE["error"].range, cmap="viridis",
                                     interpolation="gouraud", name="error",
                                     scalar_bar_args={"title": "value", "n_labels": 3})}
        a["scalar"].SetVisibility(False)
        self.actors[side] = a
        self.proxies.pop(side, None)
        if mesh.F.shape[0] >= LOD_MIN_TRIANGLES:
            px = Proxy(rgb)
            px.copy_from(rgb, scalar)
            px.actors["texture"] = view.add_mesh(px.texture, scalars="rgb", rgb=True, interpolation="gouraud",
                                                 name="mesh_lod", reset_camera=False)
            px.actors["error"] = view.add_mesh(px.error, scalars="error", clim=SCALE["error"].range, cmap="viridis",
                                               interpolation="gouraud", show_scalar_bar=False, name="error_lod",
                                               reset_camera=False)
            for actor in px.actors.values():
                actor.SetVisibility(False)
            self.proxies[side] = px
        view.add_text(f"{side}: {mesh.name} ({mesh.n_vertices} vertices)", font_size=9, name="title")
        self._range.pop(side, None)
        if self.session.texture.is_image and self.session.source is not None:
            self.set_texture(reuse=True)
        self.apply_mode()

    def source_rgb(self) -> np.ndarray:
        """The source's per-vertex colours (computed once per source mesh)."""
        if len(self._source_rgb) != self.session.source.n_vertices:
            self._source_rgb = source_texture(self.session.source)
        return self._source_rgb

    # ------------------------------------------------------------- textures
    def set_texture(self, *, reuse: bool = False, front=None, up=None) -> None:
        """Take the session's texture choice: an image carried through the source's texture coordinates
        (computed here; ``front``/``up``: the camera, for the ``view`` projection), or the colours.
        ``reuse``: keep the coordinates the session has (a new target, a session reopened)."""
        s = self.session
        for side in SIDES:
            if side in self.actors and "image" in self.actors[side]:
                self.view(side).remove_actor(self.actors[side].pop("image"))
                self.polys[side].pop("image", None)
        if not s.texture.is_image or s.source is None:
            self.image, s.texture_uv = None, None
            self.apply_mode()
            self.update_colours()
            return
        self.image = tex.image(s.texture.image)
        if not (reuse and s.texture_uv is not None and len(s.texture_uv) == s.source.n_vertices):
            s.texture_uv = tex.project_uv(s.source.V, s.texture.uv, front=front, up=up, uv=s.source.uv)
        periodic = s.texture.uv in tex.PERIODIC
        for side in SIDES:
            mesh = getattr(s, side)
            if mesh is None or side not in self.actors:
                continue
            poly = corner_poly(mesh)
            if side == "source":
                poly.active_texture_coordinates = tex.corner_uv(self.uv_x, mesh.F, periodic).reshape(-1, 2)
            texture = pv.Texture(self.image)
            texture.repeat = True
            self.polys[side]["image"] = poly
            self.actors[side]["image"] = self.view(side).add_mesh(poly, texture=texture, interpolation="gouraud",
                                                                  name="image", reset_camera=False)
        self.apply_mode()
        self.update_colours()

    def target_corner_uv(self) -> np.ndarray | None:
        """The target's per-corner texture coordinates through the map shown, ``(n_faces, 3, 2)``."""
        s = self.session
        if self.uv_x is None or s.p2p_yx is None or s.target is None:
            return None
        return tex.corner_uv(tex.pull_back(self.uv_x, s.p2p_yx), s.target.F, s.texture.uv in tex.PERIODIC)

    # ------------------------------------------------------------- colours
    def _visible(self, side: str) -> str:
        """Which actor shows a side in the session's colour mode."""
        mode = self.session.colour_mode
        if (mode in ("quality", "error") and side == "target") or (mode == "symmetry" and side == "source"):
            return "scalar"
        if self.session.texture.is_image and "image" in self.actors.get(side, {}):
            if side == "source" or self.session.p2p_yx is not None:
                return "image"
        return "texture"

    def apply_mode(self) -> None:
        engaged = bool(self._lod_reasons)
        if engaged:
            self._engage_proxies(False)  # the full actors' visibility is what the stand-ins copy
        for side, view in self.both():
            if side not in self.actors:
                continue
            shown = self._visible(side)
            for key, actor in self.actors[side].items():
                actor.SetVisibility(key == shown)
            scale = SCALE["symmetry" if side == "source" else self.session.colour_mode] if shown == "scalar" else None
            for bar in list(view.scalar_bars.values()):
                bar.SetVisibility(scale is not None)
                if scale is not None:
                    bar.SetTitle(scale.title)
            if scale is not None:
                rng = self._range.get(side, scale.range)
                self.actors[side]["scalar"].mapper.scalar_range = rng
                if side in self.proxies:
                    self.proxies[side].actors["error"].mapper.scalar_range = rng
        if engaged:
            self._engage_proxies(True)
        self.render()

    def update_colours(self) -> None:
        """The target's arrays for the map shown, in place; one render."""
        t0 = time.perf_counter()
        s = self.session
        if s.p2p_yx is None or "target" not in self.polys or s.source is None:
            return
        if not self.actors["target"][self._visible("target")].GetVisibility() and not self.stand_ins_shown:
            self.apply_mode()  # the first map of an image texture: the textured actor takes over
        mode = s.colour_mode
        scalar = self.polys["target"]["scalar"]
        if mode in ("quality", "error"):
            values = s.quality_per_target_vertex() if mode == "quality" else s.error_per_target_vertex()
            scalar.point_data["error"][:] = values if values is not None else np.nan  # not known: grey
            scalar.Modified()
        rgb = self.polys["target"]["texture"]
        if "image" in self.polys["target"]:
            self._image_stale = True
            if not (self.stand_ins_shown and "target" in self.proxies):  # else when the full mesh comes back
                self._update_image()
            if "target" in self.proxies:  # the stand-in shows the image's colour at each vertex
                rgb.point_data["rgb"][:] = tex.sample(self.image, tex.pull_back(self.uv_x, s.p2p_yx))
                rgb.Modified()
        else:
            rgb.point_data["rgb"][:] = self.source_rgb()[s.p2p_yx]
            rgb.Modified()
        if "target" in self.proxies:
            self.proxies["target"].copy_from(rgb, scalar)
        self.target.render()
        self.updates += 1
        self.update_started.append(t0)
        self.update_seconds.append(time.perf_counter() - t0)

    def _update_image(self) -> None:
        """The target's per-corner texture coordinates for the map shown (8 ms of numpy on david12)."""
        image_poly = self.polys.get("target", {}).get("image")
        if image_poly is None or not self._image_stale:
            return
        T = self.target_corner_uv()
        if T is not None:
            image_poly.active_texture_coordinates[:] = T.reshape(-1, 2)
            image_poly.Modified()
        self._image_stale = False

    def target_rgb(self) -> np.ndarray | None:
        """Per-vertex colours of the target as shown in the texture view (for a PLY export)."""
        s = self.session
        if s.p2p_yx is None:
            return None
        if self.uv_x is not None:
            return tex.sample(self.image, tex.pull_back(self.uv_x, s.p2p_yx))
        return self.source_rgb()[s.p2p_yx]

    # ------------------------------------------------------------- landmarks and the symmetry
    def show_landmarks(self) -> None:
        lm = self.session.landmarks
        for side, view in self.both():
            mesh, picks = getattr(self.session, side), lm.on(side)
            view.remove_actor("landmarks")
            if mesh is not None and picks:
                pts = np.asarray(mesh.V)[list(picks)]
                view.add_point_labels(pts, [str(i + 1) for i in range(len(picks))], name="landmarks", point_size=10,
                                      point_color="red", font_size=14, shape_opacity=0.6, always_visible=True,
                                      reset_camera=False)
            view.render()

    def show_symmetry(self, result) -> None:
        """Distance colour map with the axis on the source view; the mirrored texture on the target view."""
        s = self.session
        scalar = self.polys["source"]["scalar"]
        scalar.point_data["error"][:] = result.distance
        scalar.Modified()
        if "source" in self.proxies:
            self.proxies["source"].copy_from(error=scalar)
        view = self.target
        view.clear_actors()
        self.proxies.pop("target", None)
        poly = display_poly(s.source)
        poly.point_data["rgb"] = self.source_rgb()[result.p2p]
        view.add_mesh(poly, scalars="rgb", rgb=True, interpolation="gouraud", name="mesh")
        view.add_text("source, texture pulled through its symmetry (mirrored)", font_size=9, name="title")
        self.actors.pop("target", None)
        self.polys.pop("target", None)
        self.apply_mode()
        if len(result.axis):
            self.source.add_points(np.asarray(s.source.V)[result.axis], color="red", point_size=6,
                                   render_points_as_spheres=True, name="axis", reset_camera=False)
        self.render()

    # ------------------------------------------------------------- level of detail
    def set_lod(self, on: bool, reason: str = "camera") -> None:
        """Large meshes drawn as their coarse stand-ins (:mod:`app.lod`) while any reason holds: a camera or
        a landmark moving (both views: the cameras may be linked), or a run whose full frames are too slow."""
        before = bool(self._lod_reasons)
        (self._lod_reasons.add if on else self._lod_reasons.discard)(reason)
        if bool(self._lod_reasons) == before or not self.proxies:
            return
        if not self._lod_reasons:
            self._update_image()  # the full textured mesh comes back with the map shown
        self._engage_proxies(bool(self._lod_reasons))
        if not self._lod_reasons:
            shown = {side: self._visible(side) for side in self.actors}
            if any(not self.actors[side][key].GetVisibility() for side, key in shown.items()):
                self.apply_mode()  # the map arrived under the stand-in: the textured actor takes over now
            else:
                self.render()

    @property
    def stand_ins_shown(self) -> bool:
        return bool(self._lod_reasons) and bool(self.proxies)

    def _engage_proxies(self, on: bool) -> None:
        for side, px in self.proxies.items():
            if side not in self.actors:
                continue
            a = self.actors[side]
            full = {"texture": a.get("image") if self._visible(side) == "image" else a["texture"], "error": a["scalar"]}
            px.engage(full) if on else px.release(full)

    def run_lod(self, on: bool) -> None:
        """A run on a large target draws its updates on the stand-in when a full frame of the target view
        takes longer than RUN_FRAME_BUDGET (a software renderer); the full mesh comes back at the end."""
        if not on:
            self.set_lod(False, "run")
            return
        self.run_stand_in = None
        if "target" not in self.proxies or self._lod_reasons:
            return
        t = time.perf_counter()
        self.target.render()
        full_frame = time.perf_counter() - t
        if full_frame > RUN_FRAME_BUDGET:
            self.run_stand_in = {"full_frame_ms": 1000 * full_frame, "triangles": self.proxies["target"].n_triangles}
            log.info("a full frame of the target took %.0f ms: the run's updates draw its %d-triangle stand-in",
                     1000 * full_frame, self.proxies["target"].n_triangles)
            self.set_lod(True, "run")
            self.target.render()

    # ------------------------------------------------------------- pixels
    def screenshot(self, which: str = "both") -> np.ndarray:
        """The source view, the target view, or both side by side, as an RGB array."""
        imgs = [self.view(side).screenshot(None, return_img=True) for side in SIDES if which in ("both", side)]
        h = min(i.shape[0] for i in imgs)
        return np.concatenate([i[:h] for i in imgs], axis=1)

    def tune_for_software_gl(self) -> None:
        # Multisampling costs a software renderer several times per frame (david12's view under llvmpipe on
        # the 2-core VM, the machine busy: 240-470 ms per update with 4 samples, 76-80 ms without).
        for _, view in self.both():
            if software_renderer(view):
                view.ren_win.SetMultiSamples(0)
                log.info("software OpenGL: multisampling off")

    def close(self) -> None:
        self.closed = True
        self.source.close()
        self.target.close()

