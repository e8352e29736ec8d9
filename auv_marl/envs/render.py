"""Offscreen rendering of FormationEnv with matplotlib (Agg): top and side views; GIF writing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auv_marl.envs import core
from auv_marl.envs.build import CoreSpec

TYPE_COLORS = {
    "kinematic_auv": "tab:blue",
    "double_integrator_auv": "tab:purple",
    "auv5": "tab:green",
    "auv5_full": "tab:olive",
    "usv3": "tab:orange",
}
TRAIL_LENGTH = 200  # steps of trail kept per vehicle
VIEWS = (("top view", (0, 1), ("x [m]", "y [m]")), ("side view", (0, 2), ("x [m]", "z [m]")))
"""The two panels: title, the world axes they show (x–y, x–z; z up) and their labels."""


def scene_bounds(spec: CoreSpec, samples: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(3,) lower and upper corners of the box every frame of an episode shows.

    The leader's reference over the whole episode widened by the largest formation offset,
    the initial vehicle boxes (or states) and the obstacles, with a 10 % margin (at least
    2 m). Fixed for the episode, so the static scene is drawn once.
    """
    horizon = spec.scenario.max_steps * spec.dt
    points = [np.asarray(spec.reference.sample(t, np).position, float)
              for t in np.linspace(0.0, horizon, samples)]
    reach = max(float(np.max(np.linalg.norm(
        np.asarray(spec.formation.offsets(t, np.zeros(()), np)), axis=-1)))
        for t in np.linspace(0.0, horizon, 20))
    points = np.asarray(points)
    points = np.concatenate([points - reach, points + reach])
    for group in spec.groups:
        pos = np.asarray(group.model.position(_initial_states(group), np))
        points = np.concatenate([points, pos])
    for obstacle in spec.obstacles.obstacles:
        points = np.concatenate([points, _obstacle_corners(obstacle)])
    low, high = points.min(axis=0), points.max(axis=0)
    margin = np.maximum(0.1 * (high - low), 2.0)
    return low - margin, high + margin


def _initial_states(group) -> np.ndarray:
    if group.initial_states is not None:
        return np.asarray(group.initial_states, float)
    corners = np.stack([group.initial_low, group.initial_high])
    velocity = np.zeros((2, group.model.state_dim - corners.shape[1]))
    return np.concatenate([corners, velocity], axis=1)


def _obstacle_corners(obstacle) -> np.ndarray:
    kind = type(obstacle).__name__
    if kind == "Sphere":
        c, r = np.asarray(obstacle.center, float), float(obstacle.radius)
        return np.stack([c - r, c + r])
    if kind == "VerticalCylinder":
        c, r = np.asarray(obstacle.center_xy, float), float(obstacle.radius)
        return np.array([[c[0] - r, c[1] - r, obstacle.z_min],
                         [c[0] + r, c[1] + r, obstacle.z_max]])
    c, h = np.asarray(obstacle.center, float), np.asarray(obstacle.half_extents, float)
    return np.stack([c - h, c + h])


class Renderer:
    """Draws vehicles, trails, obstacles, formation targets and communication links.

    Two panels, the top view (x–y) and the side view (x–z), over the fixed box of
    :func:`scene_bounds`. The static scene (axes, obstacles, legend) is drawn once with
    matplotlib; every frame copies it and draws the moving parts (trails, vehicles, leader,
    targets, links, clock) on it with Pillow, a millisecond or two per frame. ``draw``
    returns an ``(H, W, 3)`` uint8 array; in human mode it also shows it in a matplotlib
    window, when a display backend is available.
    """

    def __init__(self, spec: CoreSpec, human: bool = False, size: tuple[int, int] = (640, 480)):
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.colors import to_rgb
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from PIL import Image, ImageDraw, ImageFont

        self.spec, self.human = spec, human
        self._image, self._draw = Image, ImageDraw
        self._font = ImageFont.load_default()
        dpi = 80
        figure = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
        FigureCanvasAgg(figure)
        axes = figure.subplots(2, 1, gridspec_kw={"height_ratios": (3, 1.3)})
        low, high = scene_bounds(spec)
        for ax, (title, dims, labels) in zip(axes, VIEWS):
            ax.set_xlim(low[dims[0]], high[dims[0]])
            ax.set_ylim(low[dims[1]], high[dims[1]])
            ax.set_xlabel(labels[0], fontsize=8)
            ax.set_ylabel(labels[1], fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_title(title, fontsize=8, loc="left")
            draw_obstacles_2d(ax, spec.obstacles.obstacles, dims)
        axes[0].set_aspect("equal", adjustable="box")
        self._colors = [_rgb255(to_rgb(TYPE_COLORS.get(g.model.name, "k"))) for g in spec.groups]
        handles = [Line2D([], [], ls="", marker="*", color="r", label="leader"),
                   Line2D([], [], ls="", marker="x", color="k", label="formation target")]
        handles += [Line2D([], [], ls="", marker="o", color=TYPE_COLORS.get(g.model.name, "k"),
                           label=g.model.name) for g in spec.groups]
        axes[0].legend(handles=handles, loc="upper left", fontsize=7)
        figure.suptitle(spec.scenario.name, fontsize=9)
        figure.tight_layout()
        figure.canvas.draw()
        self._background = Image.fromarray(np.asarray(figure.canvas.buffer_rgba())[..., :3])
        height = self._background.height
        self._panels = []
        for ax, (_, dims, _) in zip(axes, VIEWS):
            x0, y0, x1, y1 = ax.bbox.extents
            box = (int(np.ceil(x0)), int(np.ceil(height - y1)), int(x1), int(height - y0))
            self._panels.append((ax.transData.frozen(), dims, box))
        self._link_pairs = np.argwhere(spec.channels[0].graph.receive_matrix)
        self.trails: list[np.ndarray] = []
        self.leader_trail: list[np.ndarray] = []
        self._window = None

    def clear_trails(self) -> None:
        """Forget the drawn trails (a new episode starts)."""
        self.trails = []
        self.leader_trail = []

    def draw(self, state: core.CoreState, metrics=None) -> np.ndarray:
        """Render ``state``; returns the RGB frame."""
        spec = self.spec
        pos = np.asarray(core.positions(spec, state, np), float)
        leader = np.asarray(state.leader[:3], float)
        self.trails = (self.trails + [pos.copy()])[-TRAIL_LENGTH:]
        self.leader_trail = (self.leader_trail + [leader.copy()])[-TRAIL_LENGTH:]
        trail, lead_trail = np.asarray(self.trails), np.asarray(self.leader_trail)
        psi = np.full(spec.n_followers, state.leader[3])
        desired = leader + np.asarray(core.formation_offsets(spec, state.step * spec.dt, psi,
                                                             np))
        nodes = np.concatenate([leader[None], pos])
        frame = self._background.copy()
        height = frame.height
        for transform, dims, box in self._panels:
            panel = frame.crop(box)
            pen = self._draw.Draw(panel)

            def pixels(points, transform=transform, dims=dims, box=box):
                xy = transform.transform(np.asarray(points)[..., list(dims)].reshape(-1, 2))
                return np.column_stack([xy[:, 0] - box[0], height - xy[:, 1] - box[1]])

            for i, j in self._link_pairs:
                pen.line(pixels(nodes[[i, j]]).ravel().tolist(), fill=(170, 170, 170))
            if len(lead_trail) > 1:
                pen.line(pixels(lead_trail).ravel().tolist(), fill=(214, 39, 40))
            for group, color in zip(spec.groups, self._colors):
                for i in range(group.start, group.start + group.count):
                    if len(trail) > 1:
                        pen.line(pixels(trail[:, i]).ravel().tolist(), fill=color)
                for x, y in pixels(pos[group.start : group.start + group.count]):
                    pen.ellipse((x - 3, y - 3, x + 3, y + 3), fill=color)
            for x, y in pixels(desired):
                pen.line((x - 2, y - 2, x + 2, y + 2), fill=(0, 0, 0))
                pen.line((x - 2, y + 2, x + 2, y - 2), fill=(0, 0, 0))
            (x, y), = pixels(leader[None])
            pen.regular_polygon((x, y, 5), 5, fill=(214, 39, 40))
            frame.paste(panel, box[:2])
        self._draw.Draw(frame).text((self._panels[0][2][2] - 70, self._panels[0][2][1] + 4),
                                    f"t = {state.step * spec.dt:.1f} s", fill=(0, 0, 0),
                                    font=self._font)
        rgb = np.asarray(frame)
        if self.human:
            self._show(rgb)
        return rgb

    def _show(self, rgb: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._window is None:
            figure, ax = plt.subplots()
            ax.set_axis_off()
            self._window = (figure, ax.imshow(rgb))
        else:
            self._window[1].set_data(rgb)
        plt.pause(0.001)

    def close(self) -> None:
        """Close the window (human mode)."""
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None


def _rgb255(rgb) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgb)


def draw_obstacles_2d(ax, obstacles, dims: tuple[int, int]) -> None:
    """Outlines of spheres, vertical cylinders and boxes projected on world axes ``dims``."""
    from matplotlib.patches import Circle, Rectangle

    style = {"facecolor": "lightgray", "edgecolor": "gray", "lw": 0.6, "alpha": 0.6}
    for obstacle in obstacles:
        kind = type(obstacle).__name__
        if kind == "Sphere":
            c = np.asarray(obstacle.center, float)
            ax.add_patch(Circle((c[dims[0]], c[dims[1]]), float(obstacle.radius), **style))
        elif kind == "VerticalCylinder" and dims == (0, 1):
            ax.add_patch(Circle(tuple(obstacle.center_xy), float(obstacle.radius), **style))
        else:
            low, high = _obstacle_corners(obstacle)
            ax.add_patch(Rectangle((low[dims[0]], low[dims[1]]), high[dims[0]] - low[dims[0]],
                                   high[dims[1]] - low[dims[1]], **style))


def write_gif(frames: list[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Write RGB frames to an animated GIF (Pillow).

    Every frame is mapped (without dithering) onto one 255-colour palette made from the first
    and last frames, which is much faster than a palette per frame.
    """
    from PIL import Image

    if not frames:
        raise ValueError(f"write_gif({path}): no frames to write")
    both = np.concatenate([frames[0], frames[-1]], axis=0)
    palette = Image.fromarray(both).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def draw_obstacles(ax, obstacles) -> None:
    """Wireframes of spheres, vertical cylinders and boxes on a 3-D matplotlib axis.

    (The 3-D trajectory figure of ``rollout --plot``.)
    """
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 8j]
    for obstacle in obstacles:
        kind = type(obstacle).__name__
        if kind == "Sphere":
            c, r = np.asarray(obstacle.center), float(obstacle.radius)
            ax.plot_wireframe(
                c[0] + r * np.cos(u) * np.sin(v),
                c[1] + r * np.sin(u) * np.sin(v),
                c[2] + r * np.cos(v),
                color="gray",
                lw=0.4,
            )
        elif kind == "VerticalCylinder":
            c, r = np.asarray(obstacle.center_xy), float(obstacle.radius)
            theta, z = np.mgrid[0 : 2 * np.pi : 16j, 0:1:2j]
            zz = obstacle.z_min + z * (obstacle.z_max - obstacle.z_min)
            ax.plot_wireframe(
                c[0] + r * np.cos(theta), c[1] + r * np.sin(theta), zz, color="gray", lw=0.4
            )
        elif kind == "Box":
            c, h = np.asarray(obstacle.center), np.asarray(obstacle.half_extents)
            corners = (
                np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
                * h
                + c
            )
            for a in range(8):
                for b in range(a + 1, 8):
                    if np.sum(np.abs(corners[a] - corners[b]) > 1e-9) == 1:
                        ax.plot(*zip(corners[a], corners[b]), color="gray", lw=0.6)
