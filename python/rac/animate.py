"""An animation of the arm following its path: GIF (Pillow, which comes with matplotlib)
or MP4 (when ffmpeg is on the PATH).

A run on an N-joint arm (``panda_payload``, ``ur5_pose``, a URDF arm) is drawn in 3-D:
the links as segments between the joint frames' origins (:func:`arm_points`, from
``rac.Arm.link_poses``), the desired tip path dashed and the tip's trace; the arm is
rebuilt from the scenario the result records (:func:`arm_of_result`). What follows
describes the two-link arm's planar view.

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


def _is_arm_run(r) -> bool:
    from .task_scenarios import TaskResult

    return isinstance(r, TaskResult)


def animate(r: SimulationResult, path, fps: float = 15.0, speed: float = 1.0, dpi: int = 80, arm=None) -> Path:
    """Write an animation of ``r`` to ``path`` (``.gif``, or ``.mp4`` with ffmpeg); return the path.

    A two-link run is drawn in the plane; a run on an N-joint arm (a
    :class:`rac.task_scenarios.TaskResult`) in 3-D: the links between the joint frames
    (:func:`arm_points`), the desired tip path and the tip's trace. Its arm is ``arm``, or
    the one its result records (:func:`arm_of_result`, ValueError when it records none)."""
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
    if _is_arm_run(r):  # a run on an N-joint arm: the arm in 3-D
        arm = arm if arm is not None else arm_of_result(r)  # (refused before anything is written)
        p.parent.mkdir(parents=True, exist_ok=True)
        _animate_arm(r, p, idx, fps, dpi, arm)
        return p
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


# --- runs on N-joint arms: the arm in 3-D ------------------------------------------------

def arm_of_result(r):
    """The :class:`rac.Arm` a run on an N-joint arm ran on, rebuilt from the scenario its
    result records (``r.meta["scenario"]["arm"]``: a shipped robot or a URDF file).

    ValueError (one line) when the result does not say which arm it is (a result from
    ``rac.task_scenarios.simulate_task`` or from the study carries no scenario: rerun it
    with ``rac simulate``), when its URDF file is gone, or when the arm rebuilt does not
    put the tip where the run logged it (the URDF changed since the run)."""
    from .arm_scenario import _arm_from_source

    scen = getattr(r, "meta", {}).get("scenario") if isinstance(getattr(r, "meta", None), dict) else None
    src = scen.get("arm") if isinstance(scen, dict) else None
    if not isinstance(src, dict):
        raise ValueError(f"the result '{r.name}' does not record its arm (no scenario in its metadata), so the arm "
                         "cannot be drawn; run it with `rac simulate` (or rac.simulate(scenario)), whose results do")
    if "urdf" in src and not Path(src["urdf"]).is_file():
        raise ValueError(f"the result '{r.name}' ran on the URDF '{src['urdf']}', which is not there any more; "
                         "put it back (or rerun the scenario) to draw the arm")
    try:
        arm = _arm_from_source(src)
    except (ValueError, OSError) as exc:
        raise ValueError(f"the arm of the result '{r.name}' cannot be rebuilt: {exc}") from None
    q = np.asarray(r.q)
    if arm.dof != q.shape[1]:
        raise ValueError(f"the result '{r.name}' logs {q.shape[1]} joints but its arm ({arm.name}) has {arm.dof}")
    rows = np.unique(np.linspace(0, len(q) - 1, min(len(q), 20)).astype(int))
    tip = np.array([arm.forward_kinematics(q[i])[:3, 3] for i in rows])
    err = float(np.max(np.linalg.norm(tip - np.asarray(r.X)[rows], axis=1)))
    if not err <= ARM_TIP_TOLERANCE_M:
        raise ValueError(f"the arm rebuilt for the result '{r.name}' ({arm.name}) puts the tip {1e3 * err:.3g} mm "
                         "from where the run logged it: its description changed since the run; rerun the scenario")
    return arm


#: How far the tip of the arm rebuilt from a result may be from the logged tip [m] (the
#: same kinematics give ~1e-15 m; a changed URDF gives millimetres or more).
ARM_TIP_TOLERANCE_M = 1e-6


def arm_points(arm, q) -> np.ndarray:
    """The arm drawn as a polyline, (K, N + 2, 3) for K rows of joint angles ``q`` (K, N)
    (or (N + 2, 3) for one row): the base frame's origin, the origins of the joint frames
    F_1..F_N (``arm.link_poses(q)[:, :3, 3]``) and the tip (``arm.forward_kinematics(q)``),
    in the base frame [m]. Consecutive points are the link segments (frames that share an
    origin, as the Panda's F_1 and F_2, give a segment of zero length)."""
    q = np.asarray(q, dtype=float)
    one = q.ndim == 1
    rows = q[None, :] if one else q
    out = np.empty((len(rows), arm.dof + 2, 3))
    out[:, 0] = 0.0
    for k, qk in enumerate(rows):
        out[k, 1:-1] = np.asarray(arm.link_poses(qk))[:, :3, 3]
        out[k, -1] = np.asarray(arm.forward_kinematics(qk))[:3, 3]
    return out[0] if one else out


def _cube_limits(points: np.ndarray, margin: float = 0.05):
    lo, hi = points.min(axis=0), points.max(axis=0)
    c, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * (1 + margin) + 1e-3
    return [(c[i] - half, c[i] + half) for i in range(3)]


def _animate_arm(r, p: Path, idx: np.ndarray, fps: float, dpi: int, arm) -> None:
    """The 3-D animation of a run on an N-joint arm (see :func:`animate`)."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation

    pts = arm_points(arm, r.q[idx])
    X, Xd = np.asarray(r.X), np.asarray(r.Xd)
    step = max(1, len(r.t) // 2000)
    lim = _cube_limits(np.vstack([pts.reshape(-1, 3), Xd[::step], X[::step]]))

    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.04, top=0.93)
    ax.set_xlim(*lim[0])
    ax.set_ylim(*lim[1])
    ax.set_zlim(*lim[2])
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=25, azim=-60)
    ax.set_title(f"{r.name or 'run'}: {arm.name} ({arm.dof} joints) following its path", fontsize=10)
    ax.plot(Xd[::step, 0], Xd[::step, 1], Xd[::step, 2], "k--", lw=1.0, label="desired tip path")
    links, = ax.plot([], [], [], "o-", lw=3, color="C0", ms=4, label="arm (joint frames)")
    trace, = ax.plot([], [], [], lw=1.0, color="C1", label="tip trace")
    target, = ax.plot([], [], [], "kx", ms=6, label="desired tip now")
    pose = X.shape[1] > 3 or np.asarray(r.e).shape[1] > 3
    text = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)

    def draw(k):
        i = idx[k]
        a = pts[k]
        links.set_data_3d(a[:, 0], a[:, 1], a[:, 2])
        trace.set_data_3d(X[: i + 1 : step, 0], X[: i + 1 : step, 1], X[: i + 1 : step, 2])
        target.set_data_3d([Xd[i, 0]], [Xd[i, 1]], [Xd[i, 2]])
        e = np.asarray(r.e[i])
        s = f"t = {r.t[i]:5.2f} s\n|e_p| = {1e3 * np.linalg.norm(e[:3]):7.3f} mm"
        if pose:
            s += f"\n|e_o| = {np.degrees(np.linalg.norm(e[3:6])):7.3f} deg"
        text.set_text(s)
        return links, trace, target, text

    if p.suffix.lower() == ".gif":
        _write_gif(fig, ax, draw, len(idx), p, fps, dpi)
    else:
        FuncAnimation(fig, draw, frames=len(idx), blit=False).save(p, writer=FFMpegWriter(fps=fps), dpi=dpi)
    plt.close(fig)
