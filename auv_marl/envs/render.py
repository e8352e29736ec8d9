"""Offscreen 3D rendering of FormationEnv with matplotlib (Agg), and GIF writing."""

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


class Renderer:
    """Draws vehicles, trails, obstacles, formation targets and communication links.

    The scene's artists are made once (obstacle wireframes, one line per trail, markers,
    links) and ``draw`` only moves them, so a frame costs one canvas draw. ``draw`` returns an
    ``(H, W, 3)`` uint8 array; in human mode it also shows the figure in a window
    (``plt.pause``), when a display backend is available.
    """

    def __init__(self, spec: CoreSpec, human: bool = False, size: tuple[int, int] = (640, 480)):
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.ticker import MaxNLocator
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        self.spec = spec
        self.human = human
        self._plt = plt
        dpi = 80
        if human:
            self.fig = plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
        else:
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
            FigureCanvasAgg(self.fig)
        self.ax = ax = self.fig.add_subplot(projection="3d")
        self.trails: list[np.ndarray] = []
        self.leader_trail: list[np.ndarray] = []
        draw_obstacles(ax, spec.obstacles.obstacles)
        empty = ([], [], [])
        (self._leader_trail,) = ax.plot(*empty, "r--", lw=1)
        (self._leader,) = ax.plot(*empty, "r*", ms=9, label="leader")
        self._trails, self._markers = [], []
        for group in spec.groups:
            color = TYPE_COLORS.get(group.model.name, "k")
            self._trails += [ax.plot(*empty, color=color, lw=0.8)[0] for _ in range(group.count)]
            self._markers.append(ax.plot(*empty, "o", color=color, ms=5,
                                         label=group.model.name)[0])
        (self._desired,) = ax.plot(*empty, "kx", ms=4)
        self._link_pairs = np.argwhere(spec.channels[0].graph.receive_matrix)
        self._links = Line3DCollection([np.zeros((2, 3))] * max(1, len(self._link_pairs)),
                                       colors="gray", linewidths=0.5, alpha=0.5)
        ax.add_collection3d(self._links, autolim=False)
        for axis, label in ((ax.xaxis, "x [m]"), (ax.yaxis, "y [m]"), (ax.zaxis, "z [m]")):
            axis.set_label_text(label)
            axis.set_major_locator(MaxNLocator(4))  # tick labels are most of a frame's cost
        self._title = ax.set_title("", fontsize=9)
        ax.legend(loc="upper left", fontsize=7)

    def clear_trails(self) -> None:
        """Forget the drawn trails (a new episode starts)."""
        self.trails = []
        self.leader_trail = []

    def draw(self, state: core.CoreState, metrics=None) -> np.ndarray:
        """Render ``state``; returns the RGB frame."""
        spec = self.spec
        pos = np.asarray(core.positions(spec, state, np), float)
        leader = np.asarray(state.leader[:3], float)
        self.trails.append(pos.copy())
        self.leader_trail.append(leader.copy())
        self.trails = self.trails[-TRAIL_LENGTH:]
        self.leader_trail = self.leader_trail[-TRAIL_LENGTH:]
        trail = np.asarray(self.trails)  # (T, N, 3)
        lead_trail = np.asarray(self.leader_trail)
        self._leader_trail.set_data_3d(*lead_trail.T)
        self._leader.set_data_3d(*leader[:, None])
        for i, line in enumerate(self._trails):
            line.set_data_3d(*trail[:, i].T)
        for group, marker in zip(spec.groups, self._markers):
            marker.set_data_3d(*pos[group.start : group.start + group.count].T)
        psi = np.full(spec.n_followers, state.leader[3])
        desired = leader + core.formation_offsets(spec, state.step * spec.dt, psi, np)
        self._desired.set_data_3d(*np.asarray(desired).T)
        nodes = np.concatenate([leader[None], pos])
        self._links.set_segments([(nodes[i], nodes[j]) for i, j in self._link_pairs])
        everything = np.concatenate([trail.reshape(-1, 3), lead_trail, desired])
        center = everything.mean(axis=0)
        half = max(np.ptp(everything, axis=0).max() / 2.0, 5.0) * 1.1
        self.ax.set_xlim(center[0] - half, center[0] + half)
        self.ax.set_ylim(center[1] - half, center[1] + half)
        self.ax.set_zlim(center[2] - half, center[2] + half)
        self._title.set_text(f"{spec.scenario.name}  t = {state.step * spec.dt:.1f} s")
        self.fig.canvas.draw()
        frame = np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
        if self.human:
            self._plt.pause(0.001)
        return frame

    def close(self) -> None:
        """Close the figure."""
        if self.human:
            self._plt.close(self.fig)


def write_gif(frames: list[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Write RGB frames to an animated GIF (Pillow)."""
    from PIL import Image

    if not frames:
        raise ValueError(f"write_gif({path}): no frames to write")
    images = [Image.fromarray(f) for f in frames]
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def draw_obstacles(ax, obstacles) -> None:
    """Wireframes of spheres, vertical cylinders and boxes on a 3-D matplotlib axis."""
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
