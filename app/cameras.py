"""The two views' cameras: fitted to each mesh, linked relative to their meshes, saved and restored.

The geometry is :mod:`app.camera` (plain numpy); this module applies it to
the views of a :class:`app.views.ViewPair`.
"""

from __future__ import annotations

from .camera import AXES, bounding_sphere, fit_distance, guess_view, relative_camera

__all__ = ["CameraRig"]


class CameraRig:
    """Reset, View up, linking, and the cameras' state for a session file."""

    def __init__(self, views):
        self.views = views
        self.view_up: str | None = None  # "+X", "+Y", "+Z", or None: guessed from each mesh (app.camera)
        self.linked = False
        self._observers = []
        for _, view in views.both():
            view.iren.add_observer("StartInteractionEvent", lambda *_: views.set_lod(True))
            view.iren.add_observer("EndInteractionEvent", lambda *_: views.set_lod(False))

    def _mesh(self, view):
        return getattr(self.views.session, "source" if view is self.views.source else "target")

    def link(self, on: bool) -> None:
        """Linked views turn and zoom together, each framing its own mesh (:func:`app.camera.relative_camera`)."""
        for view, obs in self._observers:
            view.iren.remove_observer(obs)
        self._observers = []
        self.linked = on
        if on:
            a, b = self.views.source, self.views.target
            for lead, follow in ((a, b), (b, a)):
                obs = lead.iren.add_observer("InteractionEvent", lambda *_, x=lead, y=follow: self.follow(x, y))
                self._observers.append((lead, obs))
            self.follow(a, b)

    def follow(self, leader, follower) -> None:
        """``follower``'s camera framing its mesh as ``leader``'s frames its own."""
        a, b = self._mesh(leader), self._mesh(follower)
        if a is None or b is None:
            return
        cam = leader.camera
        pos, focal, up = relative_camera(cam.position, cam.focal_point, cam.up, bounding_sphere(a.V), bounding_sphere(b.V))
        fc = follower.camera
        fc.position, fc.focal_point, fc.up = tuple(pos), tuple(focal), tuple(up)
        fc.view_angle = cam.view_angle
        follower.renderer.ResetCameraClippingRange()
        follower.render()

    def reset(self) -> None:
        """Each view looks at its mesh upright and from the front (:func:`app.camera.guess_view`), fitted;
        linked views then follow the source's direction."""
        if self.views.closed:
            return
        for _, view in self.views.both():
            mesh = self._mesh(view)
            if mesh is None:
                continue
            front, up = guess_view(mesh.V, self.view_up)
            sph = bounding_sphere(mesh.V)
            w, h = view.window_size
            aspect = w / h if w > 1 and h > 1 else 1.0  # not laid out yet: the window fits again when shown
            d = 1.05 * fit_distance(sph.radius, view.camera.view_angle, aspect)
            view.camera.focal_point = tuple(sph.center)
            view.camera.position = tuple(sph.center + d * front)
            view.camera.up = tuple(up)
            view.renderer.ResetCameraClippingRange()
            view.render()
        if self.linked and self.views.session.source is not None:
            self.follow(self.views.source, self.views.target)

    def set_view_up(self, axis: str | None) -> None:
        """Up for both views: one of +X/+Y/+Z, or None to guess it from each mesh."""
        if axis is not None and axis not in AXES:
            raise ValueError(axis)
        self.view_up = axis
        self.reset()

    def source_direction(self):
        """``(front, up)`` of the source camera: the *view* texture projection looks this way."""
        import numpy as np

        cam = self.views.source.camera
        front = np.asarray(cam.position, float) - np.asarray(cam.focal_point, float)
        return front / (np.linalg.norm(front) or 1.0), np.asarray(cam.up, float)

    def state(self) -> dict:
        """Both cameras as plain lists (a session file)."""
        out = {"view_up": self.view_up, "linked": self.linked}
        for side, view in self.views.both():
            c = view.camera
            out[side] = {"position": list(map(float, c.position)), "focal_point": list(map(float, c.focal_point)),
                         "up": list(map(float, c.up)), "view_angle": float(c.view_angle)}
        return out

    def restore(self, state: dict) -> None:
        self.view_up = state.get("view_up")
        for side, view in self.views.both():
            c = state.get(side)
            if not c:
                continue
            view.camera.position, view.camera.focal_point = tuple(c["position"]), tuple(c["focal_point"])
            view.camera.up, view.camera.view_angle = tuple(c["up"]), c["view_angle"]
            view.renderer.ResetCameraClippingRange()
            view.render()
