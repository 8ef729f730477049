"""An animation of the arm following its path: GIF (Pillow, which comes with matplotlib)
or MP4 (when ffmpeg is on the PATH).

The GIF is drawn by blitting: the axes, labels and the desired path are rendered once,
and each frame redraws only the arm, the trace and the text over that background.

The arm is drawn from the logged joint angles and the link lengths recorded in the
result's scenario (1 m, 1 m when none is recorded); the desired path is dashed, the
tip's trace follows it, and the clock and the task error are written in the corner.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from .results import SimulationResult


def frame_indices(r: SimulationResult, fps: float, speed: float = 1.0) -> np.ndarray:
    """Rows of ``r`` shown at ``fps`` frames per second when ``speed`` seconds of run play
    in one second of animation (the last sample always included)."""
    if not (fps > 0 and speed > 0):
        raise ValueError(f"fps and speed must be > 0, got fps={fps}, speed={speed}")
    n = len(r.t)
    if n == 0:
        raise ValueError("the result has no samples to animate")
    times = np.arange(r.t[0], r.t[-1], speed / fps)
    idx = np.searchsorted(r.t, times).clip(0, n - 1)
    return np.unique(np.append(idx, n - 1))


def _write_gif(fig, ax, draw, frames: int, path: Path, fps: float, dpi: int) -> None:
    from PIL import Image

    fig.set_dpi(dpi)
    artists = draw(0)
    for a in artists:
        a.set_animated(True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    def render(k):
        fig.canvas.restore_region(background)
        for a in draw(k):
            ax.draw_artist(a)
        return Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())

    palette = render(frames - 1).quantize(colors=64)  # the last frame has every colour (the full trace)
    images = [render(k).quantize(palette=palette, dither=Image.Dither.NONE) for k in range(frames)]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0,
                   optimize=False)


def animate(r: SimulationResult, path, fps: float = 15.0, speed: float = 1.0, dpi: int = 80) -> Path:
    """Write an animation of ``r`` to ``path`` (``.gif``, or ``.mp4`` with ffmpeg); return the path."""
    from .plots import _arm_lengths  # selects the Agg backend when there is no display
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation

    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation file must end in .gif or .mp4, got '{p.name}'")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    idx = frame_indices(r, fps, speed)
    l1, l2 = _arm_lengths(r)
    q = r.q
    elbow = np.column_stack([l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0])])
    tip = elbow + np.column_stack([l2 * np.cos(q[:, 0] + q[:, 1]), l2 * np.sin(q[:, 0] + q[:, 1])])

    fig, ax = plt.subplots(figsize=(5, 5))
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.1, top=0.93)  # fixed: no layout pass per frame
    reach = l1 + l2
    ax.set_xlim(-0.2 * reach, 1.05 * reach)
    ax.set_ylim(-0.2 * reach, 1.05 * reach)
    ax.set_aspect("equal")
    ax.set_xlabel("$X_1$ [m]")
    ax.set_ylabel("$X_2$ [m]")
    ax.set_title(f"{r.name or 'run'}: the arm following its path")
    step = max(1, len(r.t) // 2000)  # the dashed path needs no more vertices than pixels
    ax.plot(r.Xd[::step, 0], r.Xd[::step, 1], "k--", lw=1.0, label="desired path $X_d$")
    links, = ax.plot([], [], "o-", lw=3, color="C0", ms=5, label="arm")
    trace, = ax.plot([], [], lw=1.0, color="C1", label="tip trace")
    target, = ax.plot([], [], "kx", ms=6, label="$X_d(t)$")
    text = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace")
    ax.legend(loc="lower right", fontsize=8)

    def draw(k):
        i = idx[k]
        links.set_data([0.0, elbow[i, 0], tip[i, 0]], [0.0, elbow[i, 1], tip[i, 1]])
        trace.set_data(tip[: i + 1 : step, 0], tip[: i + 1 : step, 1])
        target.set_data([r.Xd[i, 0]], [r.Xd[i, 1]])
        text.set_text(f"t = {r.t[i]:5.2f} s\n|e| = {1e3 * np.linalg.norm(r.e[i]):7.3f} mm")
        return links, trace, target, text

    p.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        _write_gif(fig, ax, draw, len(idx), p, fps, dpi)
    else:
        FuncAnimation(fig, draw, frames=len(idx), blit=True).save(p, writer=FFMpegWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return p
