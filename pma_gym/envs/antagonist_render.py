"""Drawing the antagonistic joint: both muscles hanging from a frame, their tendons on the pulley,
the link and its reference (``render_mode`` "rgb_array" or "human")."""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.render import Renderer, _muscle, _rect

TOP = 0.2  # the frame the muscles hang from, m above the pivot
PULLEY = 0.02  # the pulley's drawn radius, m (enlarged: the real one is 12 mm)
LINK = 0.2  # drawn link length, m (the uniform link of 2 l_c)


class AntagonistRenderer(Renderer):
    """The scene of the one-muscle renderer's figure, drawn for the pair: muscle 1 on the right
    (it shortens as theta grows, turning the link to the right), muscle 2 on the left."""

    def __init__(self, mode: str) -> None:
        super().__init__(None, mode)

    def draw(self, env: Any) -> np.ndarray | None:
        ax, par, jnt = self.ax, env.engine.params, env.engine.joint
        theta, _, p1, p2 = env.state
        ax.clear()
        ax.set_axis_off()
        ax.set_aspect("equal")
        ax.set_xlim(-0.24, 0.24)
        ax.set_ylim(-0.24, 0.24)
        ax.add_patch(_rect((-0.1, TOP), 0.2, 0.008, "0.3"))
        r_true, z_n = float(np.ravel(jnt.r)[0]), float(np.ravel(jnt.z_n)[0])
        p0, ps = float(np.ravel(par.p0)[0]), float(np.ravel(par.ps)[0])
        f, h = float(np.ravel(par.f)[0]), float(np.ravel(par.h)[0])
        for side, p, sign in ((PULLEY, p1, -1.0), (-PULLEY, p2, 1.0)):
            z = z_n + sign * r_true * theta
            # the muscle's diameter from its volume (4.8), D = f sqrt(1 - z^2/h^2), drawn twice as wide
            diameter = 2 * f * float(np.sqrt(max(1.0 - z**2 / h**2, 0.0)))
            fill = float(np.clip((p - p0) / (ps - p0), 0, 1))
            bottom = TOP - z
            ax.add_patch(_muscle((side, TOP), (side, bottom), diameter, (0.9, 0.6 - 0.4 * fill, 0.2)))
            ax.plot([side, side], [bottom, 0.0], color="0.1", lw=1)
        from matplotlib.patches import Circle

        ax.add_patch(Circle((0.0, 0.0), PULLEY, color="0.5"))
        ax.plot([0, LINK * np.sin(theta)], [0, -LINK * np.cos(theta)], color="0.2", lw=6,
                solid_capstyle="round")
        ref = float(env.engine.refs[0][0][0])
        ax.plot([0, LINK * np.sin(ref)], [0, -LINK * np.cos(ref)], "b--", lw=1)
        ax.text(0.02, 0.03, f"t = {float(env.engine.k[0]) * env.engine.dt:5.2f} s  "
                f"p1 = {p1 / 1e5:4.2f}  p2 = {p2 / 1e5:4.2f} bar abs", transform=ax.transAxes, fontsize=9)
        self.fig.canvas.draw()
        if self.mode == "human":
            self.fig.canvas.flush_events()
            return None
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
