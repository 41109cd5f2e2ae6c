"""Drawing the muscle and its load (or the joint) for ``render_mode`` "rgb_array" and "human"."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from pma_gym.plants import PlantKind


def _has_window_backend(name: str) -> bool:
    """Whether a matplotlib backend shows figures on screen (the non-interactive ones draw to files)."""
    return name.lower() not in ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template") and \
        not name.lower().startswith("module://matplotlib_inline")


class Renderer:
    """A small matplotlib scene, drawn off-screen (Agg) or in a window ("human")."""

    def __init__(self, plant_kind: PlantKind, mode: str) -> None:
        import matplotlib

        if mode == "rgb_array":
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(4, 4), dpi=100)
            FigureCanvasAgg(self.fig)
        else:
            import matplotlib.pyplot as plt

            if not _has_window_backend(matplotlib.get_backend()):  # e.g. no display: Agg, nothing shown
                import gymnasium as gym

                gym.logger.warn(
                    f"render_mode='human' but matplotlib's backend is {matplotlib.get_backend()!r}, which "
                    "opens no window (no display?); use render_mode='rgb_array' to get the frames"
                )
            matplotlib.interactive(True)
            self.fig = plt.figure(figsize=(4, 4), dpi=100)
        self.kind, self.mode = plant_kind, mode
        self.ax = self.fig.add_axes((0, 0, 1, 1))

    def draw(self, env: Any) -> np.ndarray | None:
        ax, par = self.ax, env.params
        p, z, _ = env.state
        ax.clear()
        ax.set_axis_off()
        ax.set_aspect("equal")
        # muscle diameter from its volume (4.8): V = pi/4 D^2 z  ->  D = f*sqrt(1 - z^2/h^2)
        diameter = float(par.f * np.sqrt(max(1.0 - z**2 / par.h**2, 0.0)))
        fill = float(np.clip((p - par.p0) / (par.ps - par.p0), 0, 1))
        colour = (0.9, 0.6 - 0.4 * fill, 0.2)
        ref = env.reference(env.t)[0][0]
        if self.kind.scene == "hanging mass":
            ax.set_xlim(-0.05, 0.05)
            ax.set_ylim(-0.095, 0.005)
            ax.fill_between([-0.03, 0.03], 0, 0.004, color="0.3")
            ax.add_patch(_muscle((0, 0), (0, -z), diameter, colour))
            ax.add_patch(_rect((-0.012, -z - 0.016), 0.024, 0.016, "0.2"))
            ax.plot([-0.025, 0.025], [-ref, -ref], "b--", lw=1)
        else:
            alpha = float(np.nan_to_num(env.output(min(z, par.z0), 0.0)[0]))
            L = par.L
            ax.set_xlim(-0.015, 0.115)
            ax.set_ylim(-0.015, 0.115)
            ax.plot([0, L], [0, 0], color="0.3", lw=6, solid_capstyle="round")
            tip = (L * np.cos(alpha), L * np.sin(alpha))
            ax.plot([0, tip[0]], [0, tip[1]], color="0.2", lw=6, solid_capstyle="round")
            # drawn between the link midpoints; its drawn length is schematic, not z
            a, b = (L / 2, 0.0), (L / 2 * np.cos(alpha), L / 2 * np.sin(alpha))
            ax.add_patch(_muscle(a, b, diameter, colour))
            ax.plot([tip[0]], [tip[1]], "s", color="0.1", ms=14)
            ax.plot([0, L * np.cos(ref)], [0, L * np.sin(ref)], "b--", lw=1)
        ax.text(0.02, 0.03, f"t = {env.t:5.2f} s  p = {p / 1e5:4.2f} bar",
                transform=ax.transAxes, fontsize=9)
        self.fig.canvas.draw()
        if self.mode == "human":
            self.fig.canvas.flush_events()
            return None
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        if self.mode == "human":
            import matplotlib.pyplot as plt

            plt.close(self.fig)


def _muscle(a: tuple, b: tuple, diameter: float, colour: Any):
    """An ellipse from point a to point b, ``diameter`` wide: the inflated braided sleeve."""
    from matplotlib.patches import Ellipse

    (xa, ya), (xb, yb) = a, b
    length = float(np.hypot(xb - xa, yb - ya))
    angle = float(np.degrees(np.arctan2(yb - ya, xb - xa)))
    return Ellipse(((xa + xb) / 2, (ya + yb) / 2), length, diameter, angle=angle, color=colour)


def _rect(corner: tuple, w: float, h: float, colour: Any):
    from matplotlib.patches import Rectangle

    return Rectangle(corner, w, h, color=colour)
