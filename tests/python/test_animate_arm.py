"""`rac animate` of a run on an N-joint arm (the arm in 3-D), and `rac compare` / `rac sweep`
on the N-joint scenarios (they run, or refuse with one line naming the option)."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest

import rac
from rac import animate as anim
from rac.cli import main
from rac.task_scenarios import TaskResult

from arm_fixtures import CHAINS, write

pytest.importorskip("PIL")


@pytest.fixture(scope="module")
def panda_run():
    return rac.simulate("panda_payload", duration=0.3)


def _exit(argv, capsys):
    """main(argv)'s exit status and stderr (the study's parsers exit through SystemExit)."""
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    return rc, capsys.readouterr().err


def test_arm_points_are_the_joint_frames_of_the_logged_q(panda_run):
    r = panda_run
    arm = anim.arm_of_result(r)
    assert arm.name == "panda" and arm.dof == 7
    idx = anim.frame_indices(r, 15.0)
    pts = anim.arm_points(arm, r.q[idx])
    assert pts.shape == (len(idx), 7 + 2, 3)
    for k, i in enumerate(idx):
        frames = np.asarray(arm.link_poses(r.q[i]))
        assert frames.shape == (7, 4, 4)
        np.testing.assert_array_equal(pts[k, 0], 0.0)  # the base frame's origin
        np.testing.assert_array_equal(pts[k, 1:-1], frames[:, :3, 3])
        np.testing.assert_array_equal(pts[k, -1], np.asarray(arm.forward_kinematics(r.q[i]))[:3, 3])
        # the drawn tip is where the run logged the tip (same kinematics: to rounding)
        np.testing.assert_allclose(pts[k, -1], r.X[i], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(anim.arm_points(arm, r.q[idx[-1]]), pts[-1])  # one row: (N + 2, 3)


def test_animation_draws_those_points_and_the_arm_moves(panda_run, tmp_path, monkeypatch):
    from PIL import Image

    r = panda_run
    arm = anim.arm_of_result(r)
    idx = anim.frame_indices(r, 15.0)
    drawn = []
    original = anim._write_gif

    def spy(fig, ax, draw, frames, path, fps, dpi):  # what each frame draws, then the real GIF
        for k in range(frames):
            links = draw(k)[0]
            drawn.append(np.column_stack(links.get_data_3d()))
        original(fig, ax, draw, frames, path, fps, dpi)

    monkeypatch.setattr(anim, "_write_gif", spy)
    out = anim.animate(r, tmp_path / "panda.gif", fps=15.0)
    assert len(drawn) == len(idx) >= 5
    for k, i in enumerate(idx):
        np.testing.assert_array_equal(drawn[k][1:-1], np.asarray(arm.link_poses(r.q[i]))[:, :3, 3])
    moved = np.linalg.norm(drawn[-1] - drawn[0], axis=1).max()
    assert moved > 1e-3, f"the arm moved {1e3 * moved:.3f} mm in 0.3 s"

    with Image.open(out) as im:
        assert im.n_frames == len(idx)
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    h = frames[0].shape[0]
    body = slice(h // 4, h)  # below the clock and error text of the top-left corner
    for a, b in zip(frames, frames[1:]):
        assert np.abs(a[body] - b[body]).sum() > 0, "consecutive frames draw the same arm"


def test_cli_animates_a_shipped_arm_and_a_saved_result(tmp_path, capsys):
    for name in ("panda_payload", "ur5_pose"):
        out = tmp_path / f"{name}.gif"
        assert main(["animate", "--scenario", name, "--duration", "0.3", "--out", str(out)]) == 0
        assert out.stat().st_size > 0
        assert "in 3-D" in capsys.readouterr().out
    assert main(["simulate", "--scenario", "ur5_pose", "--duration", "0.3", "--no-figures",
                 "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    out = tmp_path / "from_result.gif"
    assert main(["animate", "--result", str(tmp_path / "ur5_pose.npz"), "--out", str(out)]) == 0
    assert "ur5 in 3-D" in capsys.readouterr().out and out.is_file()
    # the two-link arm keeps its planar view
    assert main(["animate", "--scenario", "tuned", "--duration", "0.3", "--out", str(tmp_path / "t.gif")]) == 0
    assert "3-D" not in capsys.readouterr().out


def test_a_result_that_does_not_record_its_arm_is_refused(tmp_path, capsys):
    from rac.task_scenarios import simulate_task

    p = simulate_task("panda_payload", duration=0.2).save(tmp_path / "bare.npz")  # no scenario in its metadata
    out = tmp_path / "bare.gif"
    rc, err = _exit(["animate", "--result", str(p), "--out", str(out)], capsys)
    assert rc == 2 and "--result" in err and "does not record its arm" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_a_saved_mujoco_run_is_drawn_on_its_arm(tmp_path, capsys):
    pytest.importorskip("mujoco")
    sc = rac.scenario("panda_payload")
    sc.duration, sc.plant = 0.2, "mujoco"
    r = rac.simulate(sc)
    assert r.meta["scenario"]["plant"] == "mujoco"
    p = r.save(tmp_path / "mj.npz")
    out = tmp_path / "mj.gif"
    assert main(["animate", "--result", str(p), "--out", str(out)]) == 0  # MuJoCo's tip is the arm's FK
    assert "panda in 3-D" in capsys.readouterr().out and out.is_file()


def test_a_urdf_arm_from_config_and_its_saved_result(tmp_path, capsys):
    urdf = write(tmp_path, "iiwa_like")
    arm = rac.Arm.from_urdf(urdf, *CHAINS["iiwa_like"])
    toml = rac.save_scenario(rac.Scenario.for_arm(arm, task="position", duration=1.0), tmp_path / "my_arm.toml",
                             name="my_arm")
    out = tmp_path / "my_arm.gif"
    assert main(["animate", "--config", str(toml), "--duration", "0.3", "--out", str(out)]) == 0
    assert "iiwa_like in 3-D" in capsys.readouterr().out and out.is_file()
    assert main(["simulate", "--config", str(toml), "--duration", "0.3", "--no-figures",
                 "--out", str(tmp_path / "res")]) == 0
    capsys.readouterr()
    res = tmp_path / "res" / "my_arm.npz"
    r = TaskResult.load(res)
    assert r.meta["scenario"]["arm"]["urdf"] == str(urdf.resolve())
    np.testing.assert_array_equal(anim.arm_points(anim.arm_of_result(r), r.q[-1])[1:-1],
                                  np.asarray(arm.link_poses(r.q[-1]))[:, :3, 3])

    # the URDF edited since the run (a link 1 cm longer): refused, not drawn on the wrong arm
    shutil.copy(urdf, tmp_path / "kept.urdf")
    urdf.write_text(urdf.read_text().replace('xyz="0 0 0.2155"', 'xyz="0 0 0.2255"'))
    rc, err = _exit(["animate", "--result", str(res), "--out", str(tmp_path / "x.gif")], capsys)
    assert rc == 2 and "changed since the run" in err and not (tmp_path / "x.gif").exists()
    # the URDF gone
    urdf.unlink()
    rc, err = _exit(["animate", "--result", str(res), "--out", str(tmp_path / "x.gif")], capsys)
    assert rc == 2 and str(urdf.resolve()) in err and "not there any more" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "x.gif").exists()


def _rows(p):
    with open(p, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", ["panda_payload", "ur5_pose"])
def test_compare_and_sweep_run_on_the_n_joint_scenarios(name, tmp_path, capsys):
    pytest.importorskip("pandas")
    out = tmp_path / "compare"
    assert main(["compare", "--scenario", name, "--laws", "proposed,pd_gravity", "--conditions", "nominal",
                 "--duration", "0.2", "--quiet", "--out", str(out)]) == 0
    rows = _rows(out / "compare.csv")
    assert [(r["scenario"], r["law"]) for r in rows] == [(name, "proposed"), (name, "pd_gravity")]
    assert all(abs(float(r["duration_s"]) - 0.2) < 1e-9 for r in rows)
    out = tmp_path / "sweep"
    assert main(["sweep", "--scenario", name, "--runs", "2", "--laws", "proposed", "--spread", "0.1",
                 "--duration", "0.2", "--quiet", "--out", str(out)]) == 0
    rows = _rows(out / "runs.csv")
    assert len(rows) == 2 and {r["scenario"] for r in rows} == {name}
    assert rows[0]["link_mass_scale"] != rows[1]["link_mass_scale"]  # two different plant draws
    capsys.readouterr()


def test_compare_and_sweep_refuse_what_cannot_apply_naming_the_option(tmp_path, capsys):
    pytest.importorskip("pandas")
    urdf = write(tmp_path, "iiwa_like")
    arm = rac.Arm.from_urdf(urdf, *CHAINS["iiwa_like"])
    toml = rac.save_scenario(rac.Scenario.for_arm(arm, duration=1.0), tmp_path / "my_arm.toml", name="my_arm")
    out = tmp_path / "out"
    for cmd in ("compare", "sweep"):
        rc, err = _exit([cmd, "--config", str(toml), "--runs" if cmd == "sweep" else "--quiet"]
                        + (["1"] if cmd == "sweep" else []) + ["--out", str(out)], capsys)
        assert rc == 2 and "argument --config" in err and "iiwa_like" in err, err
        assert len(err.strip().splitlines()) == 1
    rc, err = _exit(["compare", "--scenario", "panda_payload", "--conditions", "delay_1", "--out", str(out)], capsys)
    assert rc == 2 and "argument --conditions" in err and "delay_samples" in err
    rc, err = _exit(["sweep", "--scenario", "ur5_pose", "--preset", "noise_tradeoff", "--out", str(out)], capsys)
    assert rc == 2 and "argument --preset" in err
    assert not out.exists()
