"""Interactive point picker for the tower photographs (``flyby pick``), with matplotlib.

Shows each photograph of ``photos.csv`` with what the automatic measurement found drawn on
it (hollow markers: the aircraft nose, tail and reference point, and the surveyed lights
reprojected with the orientation found), and lets the user place, drag and delete manual
points (filled orange markers). Every change is saved at once to the picks file
(:mod:`flyby.io.picks`, atomically), which ``flyby process`` then uses in preference to the
automatic detection.

Mouse: left click places the point being picked; pressing on a shown point (within
:data:`GRAB_PX` screen pixels) and dragging moves it (a prefilled automatic point so
moved or clicked becomes a manual pick); the scroll wheel zooms about the cursor; the right
(or middle) button drags the view. Keys:

=============  ============================================================================
``n t r``      pick the nose, the tail, the reference point
``l``          pick lights; ``]`` / ``[`` select the next / previous light (named in the
               title); after a light is placed the next one is selected
``u`` ctrl+z   undo the last change (on whichever photo it was)
``x`` del      delete the manual pick nearest the cursor (else the one being picked)
``right``      next photo (also ``pagedown``, space); ``left``: previous (``pageup``)
``+ -``        zoom in / out; ``a``: zoom on the aircraft; ``h`` home: whole photo
``s``          save (saving is automatic; this confirms); ``q`` escape: close
=============  ============================================================================

The event handlers only use the events' data coordinates, key and button, so the picker
runs, and is tested, on a figure with the non-interactive Agg canvas fed with synthetic
:class:`matplotlib.backend_bases.MouseEvent` and ``KeyEvent`` objects.
"""

from __future__ import annotations

import getpass
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flyby.gui.picker_points import AutoPoints, automatic_points, lights_from_picks
from flyby.io.picks import (
    POINT_KINDS,
    PhotoPicks,
    check_picks,
    now_iso,
    picks_path,
    read_picks,
    write_picks,
)
from flyby.io.site import read_photos, read_site
from flyby.photogrammetry.process import read_image

__all__ = ["PointPicker", "AutoPoints", "GRAB_PX", "gui_backend", "HEADLESS_MESSAGE"]

#: A press this close to a shown point grabs it [screen px].
GRAB_PX = 10.0
HEADLESS_MESSAGE = (
    "flyby pick needs a graphical display, and matplotlib found none here (backend {backend!r}"
    "{why}). Pick on a machine with a screen: copy the folder {folder} there, run "
    "`flyby pick {folder}`, and copy its picks.json back beside the photos (or use `ssh -X`; "
    "or MPLBACKEND=webagg flyby pick {folder}, and open the address it prints in a browser). "
    "`flyby process` then uses the picks.")
_COLOURS = {"nose": "red", "tail": "dodgerblue", "reference": "magenta", "light": "lime"}
_MANUAL = "orange"


def gui_backend() -> str | None:
    """The interactive matplotlib backend that ``plt.show()`` would use, or None if there is
    none (no display, or a non-interactive backend such as Agg is forced)."""
    import matplotlib
    from matplotlib.backends import BackendFilter, backend_registry
    name = str(matplotlib.get_backend()).lower()
    if name.startswith("module://"):
        return None if "inline" in name else name
    return name if name in backend_registry.list_builtin(BackendFilter.INTERACTIVE) else None


def _target_name(target: str) -> str:
    return target.split(":", 1)[1] if target.startswith("light:") else target


class PointPicker:
    """The picker of the photos of `photo_dir` on a matplotlib `figure`.

    Parameters
    ----------
    photo_dir : path-like   folder with ``site.toml``, ``photos.csv`` and the photos.
    figure : matplotlib Figure, optional   default: a new Figure on an Agg canvas.
    photo : str, optional   start with this photo (its name in ``photos.csv``).
    user : str, optional   recorded as ``picked_by`` (default: the login name).
    auto : bool   prefill with the automatic detections.
    light_sigma_px : float   PSF standard deviation of the lights for the detection [px].
    clock : callable returning an ISO time, optional   for ``picked_at``.
    """

    def __init__(self, photo_dir: str | os.PathLike, *, figure=None, photo: str | None = None,
                 user: str | None = None, auto: bool = True, light_sigma_px: float = 1.6,
                 clock: Callable[[], str] = now_iso):
        self.photo_dir = Path(photo_dir)
        self.site = read_site(self.photo_dir)
        self.records = read_photos(self.photo_dir, self.site)
        files = [r.file for r in self.records]
        self.picks = read_picks(self.photo_dir, light_names=self.site.light_names,
                                photo_files=files)
        if photo is not None and photo not in files:
            raise ValueError(f"--photo {photo!r} is not listed in photos.csv "
                             f"({len(files)} photos: {', '.join(files[:5])}...)")
        if user is None:
            try:
                user = getpass.getuser()
            except (KeyError, OSError):
                user = ""
        self.user, self.auto, self.clock = user, auto, clock
        self.light_sigma_px = light_sigma_px
        self.index = files.index(photo) if photo is not None else 0
        self.mode = "nose"
        self.light = 0
        self.undo_stack: list[tuple[str, PhotoPicks | None]] = []
        self.closed = False
        self.message = ""
        self._auto: dict[str, AutoPoints] = {}
        self._drag: str | None = None
        self._pan: tuple[float, float] | None = None
        if figure is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            figure = Figure(figsize=(12, 8))
            FigureCanvasAgg(figure)
        self.fig = figure
        self.ax = figure.add_axes((0.01, 0.01, 0.98, 0.93))
        canvas = figure.canvas
        manager = getattr(canvas, "manager", None)
        if manager is not None and getattr(manager, "key_press_handler_id", None) is not None:
            canvas.mpl_disconnect(manager.key_press_handler_id)   # our keys, not the defaults
        for name, fun in (("button_press_event", self.on_press),
                          ("button_release_event", self.on_release),
                          ("motion_notify_event", self.on_motion),
                          ("key_press_event", self.on_key), ("scroll_event", self.on_scroll)):
            canvas.mpl_connect(name, fun)
        self._artists: list = []
        self._ghost = self.ax.plot([], [], marker="x", ms=14, mew=1.5, color=_MANUAL,
                                   ls="none", zorder=4)[0]     # where a drag would place
        self._image_artist = None
        self._image_file: str | None = None
        self._shape: tuple[int, int] | None = None
        self.image: np.ndarray | None = None
        self.show(self.index)

    # --- state ------------------------------------------------------------------------
    @property
    def record(self):
        """The photo shown (a :class:`flyby.io.site.PhotoRecord`)."""
        return self.records[self.index]

    @property
    def current(self) -> PhotoPicks:
        """The picks of the photo shown (empty if none)."""
        f = self.record.file
        return self.picks.get(f, PhotoPicks(f))

    @property
    def target(self) -> str:
        """What a click places: ``nose``, ``tail``, ``reference`` or ``light:<name>``."""
        return f"light:{self.site.light_names[self.light]}" if self.mode == "light" \
            else self.mode

    def auto_points(self, index: int | None = None) -> AutoPoints:
        """The automatic measurement of photo `index` (default: shown), cached."""
        rec = self.records[self.index if index is None else index]
        if rec.file not in self._auto:
            self._auto[rec.file] = self._measure(rec)
        return self._auto[rec.file]

    def _measure(self, rec) -> AutoPoints:
        image = self.image if self._image_file == rec.file else \
            read_image(rec.resolve(self.photo_dir))
        if image is None:
            return AutoPoints("unreadable image")
        if not self.auto:
            return AutoPoints("automatic detection off")
        return automatic_points(image, self.site, rec.camera, self.light_sigma_px)

    def shown_points(self) -> dict[str, tuple[np.ndarray, bool]]:
        """Every point drawn: target -> (pixel, manual?)."""
        a, p = self.auto_points(), self.current
        out: dict[str, tuple[np.ndarray, bool]] = {}
        for kind in POINT_KINDS:
            if p.point(kind) is not None:
                out[kind] = (p.point(kind), True)
            elif getattr(a, f"{kind}_px") is not None:
                out[kind] = (getattr(a, f"{kind}_px"), False)
        for name, uv in self.predicted_lights().items():
            out[f"light:{name}"] = (uv, False)
        for name, uv in p.lights.items():
            out[f"light:{name}"] = (uv, True)
        return out

    def predicted_lights(self) -> dict[str, np.ndarray]:
        """Lights reprojected: from the automatic pose, else from >= 2 picked lights."""
        a = self.auto_points()
        if a.lights is not None:
            return a.lights
        if self._shape is None:
            return {}
        return lights_from_picks(self.site, self.record.camera, self._shape[::-1],
                                 self.current.lights)

    # --- changes ----------------------------------------------------------------------
    def _set(self, new: PhotoPicks | None, *, record_undo: bool = True) -> None:
        f = self.record.file
        if new is not None and record_undo:
            size = None if self._shape is None else (self._shape[1], self._shape[0])
            try:     # what the reader would refuse is not placed (flyby.io.picks.check_picks)
                check_picks(new, f, size)
            except ValueError as exc:
                self.message = f"not placed: {str(exc).removeprefix(f + ': ')}"
                self.redraw()
                return
        if record_undo:
            self.undo_stack.append((f, self.picks.get(f)))
        if new is None or new.empty:
            self.picks.pop(f, None)
        else:
            self.picks[f] = new
        self.save()
        self.redraw()

    def place(self, target: str, uv) -> None:
        """Place `target` (``nose``, ``tail``, ``reference``, ``light:<name>``) at `uv` [px]."""
        uv = np.asarray(uv, float)
        kw = dict(picked_by=self.user, picked_at=self.clock())
        cur = self.current
        if target.startswith("light:"):
            name = _target_name(target)
            if name not in self.site.light_names:
                raise ValueError(f"target: no light {name!r} in the site")
            self._set(cur.with_light(name, uv, **kw))
        else:
            self._set(cur.with_point(target, uv, **kw))

    def remove(self, target: str) -> bool:
        """Delete the manual pick `target`; False if there was none."""
        cur = self.current
        if target.startswith("light:"):
            if _target_name(target) not in cur.lights:
                return False
            self._set(cur.with_light(_target_name(target), None))
        else:
            if cur.point(target) is None:
                return False
            self._set(cur.with_point(target, None))
        return True

    def undo(self) -> bool:
        """Undo the last change (showing its photo); False if there is nothing to undo."""
        if not self.undo_stack:
            self.message = "nothing to undo"
            self.redraw()
            return False
        f, old = self.undo_stack.pop()
        files = [r.file for r in self.records]
        if files[self.index] != f:
            self.show(files.index(f))
        self._set(old, record_undo=False)
        return True

    def save(self) -> Path | None:
        """Write the picks file (atomically: a crash leaves the previous one); None when it
        could not be written (full disk, read-only): the picks stay in this window, said in
        its title and on stderr, and the next change saves them all again."""
        try:
            path = write_picks(self.photo_dir, self.picks)
        except OSError as exc:
            self.message = f"NOT SAVED ({exc.strerror or exc}): free the disk, then change a pick"
            print(f"flyby pick: {picks_path(self.photo_dir)} not saved: {exc}", file=sys.stderr)
            return None
        self.message = f"saved {path.name}"
        return path

    # --- view -------------------------------------------------------------------------
    def show(self, index: int) -> None:
        """Show photo `index` (of ``photos.csv``), whole."""
        if not 0 <= index < len(self.records):
            raise ValueError(f"index must be in 0..{len(self.records) - 1}, got {index}")
        self.index = index
        rec = self.record
        self.image = read_image(rec.resolve(self.photo_dir))
        self._image_file = rec.file
        if self._image_artist is not None:
            self._image_artist.remove()
            self._image_artist = None
        if self.image is not None:
            self._shape = self.image.shape[:2]
            self._image_artist = self.ax.imshow(self.image, interpolation="nearest", zorder=0)
        else:
            self._shape = None
        self.ax.set_axis_off()
        self.reset_view()

    def next_photo(self, step: int = 1) -> None:
        self.show((self.index + step) % len(self.records))

    def reset_view(self) -> None:
        h, w = self._shape if self._shape is not None else (1, 1)
        self.ax.set_xlim(-0.5, w - 0.5)
        self.ax.set_ylim(h - 0.5, -0.5)
        self.redraw()

    def zoom(self, factor: float, centre=None) -> None:
        """Zoom in by `factor` (> 1) or out (< 1) about `centre` [px] (default: view centre)."""
        x0, x1 = self.ax.get_xlim()
        y0, y1 = self.ax.get_ylim()
        cx, cy = ((x0 + x1) / 2, (y0 + y1) / 2) if centre is None else centre
        self.ax.set_xlim(cx + (x0 - cx) / factor, cx + (x1 - cx) / factor)
        self.ax.set_ylim(cy + (y0 - cy) / factor, cy + (y1 - cy) / factor)
        self.fig.canvas.draw_idle()

    def zoom_aircraft(self) -> None:
        pts = [uv for t, (uv, _) in self.shown_points().items() if not t.startswith("light:")]
        if not pts:
            self.message = "no aircraft point to zoom on"
            return self.redraw()
        pts = np.array(pts)
        c, half = pts.mean(0), max(0.8 * np.ptp(pts, axis=0).max(), 30.0)
        self.ax.set_xlim(c[0] - half, c[0] + half)
        self.ax.set_ylim(c[1] + 0.67 * half, c[1] - 0.67 * half)
        self.fig.canvas.draw_idle()

    def redraw(self) -> None:
        for a in self._artists:
            a.remove()
        self._artists = []
        for target, (uv, manual) in self.shown_points().items():
            kind = "light" if target.startswith("light:") else target
            selected = target == self.target
            c = _MANUAL if manual else _COLOURS[kind]
            ms = 9 if kind == "light" else 12
            self._artists += self.ax.plot([uv[0]], [uv[1]], marker="+" if manual else "o",
                                          ms=ms + (4 if selected else 0), mew=1.5, color=c,
                                          mfc="none", ls="none", zorder=3)
            self._artists.append(self.ax.annotate(
                _target_name(target), uv, xytext=(6, 6), textcoords="offset points",
                color=c, fontsize=7 if kind == "light" else 9, zorder=3,
                fontweight="bold" if selected else "normal"))
        rec, a = self.record, self.auto_points()
        what = self.target.replace("light:", "light ")
        self.ax.set_title(f"{self.index + 1}/{len(self.records)}  {rec.file} ({rec.camera})  |  "
                          f"picking: {what}  |  auto: {a.status}  |  {self.message}  "
                          f"[n t r l ] [ u x, arrows, a h + -, q]", fontsize=9, loc="left")
        self.fig.canvas.draw_idle()

    # --- events -----------------------------------------------------------------------
    def _nearest(self, event, manual_only: bool = False) -> str | None:
        best, dmin = None, GRAB_PX
        xy = np.array([event.x, event.y], float)
        for target, (uv, manual) in self.shown_points().items():
            if manual_only and not manual:
                continue
            d = float(np.linalg.norm(self.ax.transData.transform(uv) - xy))
            if d <= dmin:
                best, dmin = target, d
        return best

    def _toolbar_busy(self) -> bool:
        tb = getattr(self.fig.canvas, "toolbar", None)
        return tb is not None and str(getattr(tb, "mode", "")) != ""

    def on_press(self, event) -> None:
        if event.inaxes is not self.ax or event.xdata is None or self._toolbar_busy():
            return
        if event.button in (2, 3):
            self._pan = (event.xdata, event.ydata)
        elif event.button == 1:
            self._drag = self._nearest(event) or self.target
            self._ghost.set_data([event.xdata], [event.ydata])

    def on_motion(self, event) -> None:
        if event.inaxes is not self.ax or event.xdata is None:
            return
        if self._pan is not None:
            dx, dy = self._pan[0] - event.xdata, self._pan[1] - event.ydata
            self.ax.set_xlim(*(np.array(self.ax.get_xlim()) + dx))
            self.ax.set_ylim(*(np.array(self.ax.get_ylim()) + dy))
            self.fig.canvas.draw_idle()
        elif self._drag is not None:
            self._ghost.set_data([event.xdata], [event.ydata])
            self.fig.canvas.draw_idle()

    def on_release(self, event) -> None:
        target, self._drag = self._drag, None
        self._ghost.set_data([], [])
        if self._pan is not None:
            self._pan = None
            return
        if target is None or event.inaxes is not self.ax or event.xdata is None:
            return
        placed_light = target == self.target and self.mode == "light"
        self.place(target, (event.xdata, event.ydata))
        if placed_light:
            self.light = (self.light + 1) % len(self.site.light_names)
            self.redraw()

    def on_scroll(self, event) -> None:
        if event.inaxes is self.ax and event.xdata is not None:
            self.zoom(1.25 if event.button == "up" else 0.8, (event.xdata, event.ydata))

    def on_key(self, event) -> None:
        k = event.key
        modes = {"n": "nose", "t": "tail", "r": "reference", "l": "light"}
        if k in modes:
            self.mode = modes[k]
            self.redraw()
        elif k in ("]", "["):
            self.mode = "light"
            self.light = (self.light + (1 if k == "]" else -1)) % len(self.site.light_names)
            self.redraw()
        elif k in ("u", "ctrl+z"):
            self.undo()
        elif k in ("x", "delete", "backspace"):
            near = self._nearest(event, manual_only=True) if event.x is not None else None
            if not self.remove(near or self.target):
                self.message = "no manual pick to delete here"
                self.redraw()
        elif k in ("right", "pagedown", " "):
            self.next_photo(1)
        elif k in ("left", "pageup"):
            self.next_photo(-1)
        elif k in ("+", "="):
            self.zoom(1.5, (event.xdata, event.ydata) if event.inaxes is self.ax else None)
        elif k == "-":
            self.zoom(1 / 1.5, (event.xdata, event.ydata) if event.inaxes is self.ax else None)
        elif k in ("h", "home"):
            self.reset_view()
        elif k == "a":
            self.zoom_aircraft()
        elif k in ("s", "ctrl+s"):
            self.save()
            self.redraw()
        elif k in ("q", "escape"):
            self.closed = True
            import matplotlib.pyplot as plt
            if plt.fignum_exists(getattr(self.fig, "number", -1)):
                plt.close(self.fig)

    @property
    def picks_file(self) -> Path:
        return picks_path(self.photo_dir)
