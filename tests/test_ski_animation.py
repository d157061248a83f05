"""Leg sequence (Bruzzo et al. (Sports Engineering) Fig. 17) and the animated GIF: axes, a valid GIF, the report."""

import os

import numpy as np
import pandas as pd
import pytest
from matplotlib.animation import PillowWriter
from PIL import Image

from skatesim.errors import ParameterError
from skatesim.report.ski_animation import leg_animation, leg_animation_gif, leg_points, leg_sequence_figure


def _push(t, side="l", heading=0.3, x0=0.0):
    """A leg table like the models': ski gliding along its line, a leg that extends over the push."""
    s = -1.0 if side == "r" else 1.0
    e = np.array([np.cos(s * heading), np.sin(s * heading), 0.0])
    tau = (t - t[0]) / (t[-1] - t[0])
    ski = np.array([x0, 0.0, 0.0]) + 5.0 * (t - t[0])[:, None] * e
    ankle = ski + [0.0, 0.0, 0.1]
    knee = ankle + np.column_stack([0.1 + 0.1 * tau, s * (0.05 + 0.1 * tau), 0.42 + 0 * tau])
    hip = knee + np.column_stack([-0.05 + 0.1 * tau, -s * 0.1 * tau, 0.4 + 0.03 * tau])
    cols = {"time": t}
    for name, xyz in (("ski_com", ski), ("ankle", ankle), ("knee", knee), ("hip", hip)):
        for a, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = xyz[:, a]
    return pd.DataFrame(cols)


@pytest.fixture(scope="module")
def single():
    return _push(np.linspace(0.0, 0.55, 111))


@pytest.fixture(scope="module")
def strides():
    frames, x0 = [], 0.0
    for k, side in enumerate("lrl"):
        df = _push(np.linspace(0.59 * k, 0.59 * (k + 1), 60), side, x0=x0)
        df["stride"], df["side"] = k + 1, side
        x0 = df["ski_com_x"].iloc[-1]
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def test_sequence_figure_has_the_three_views_and_a_time_scale(single):
    fig = leg_sequence_figure(single, n_frames=6)
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert set(axes) == {"side", "rear", "top", "time"}
    assert axes["side"].get_xlabel() == "x [m]" and axes["side"].get_ylabel() == "z [m]"
    assert axes["rear"].get_xlabel() == "y [m]" and axes["rear"].xaxis_inverted()   # seen from behind
    assert axes["top"].get_ylabel() == "y [m]"
    # 3 paths + 6 instants x (4 segments + hip marker) in every view
    assert len(axes["side"].lines) == 3 + 6 * 5
    # the first stick stands on the ski at the first sample, the last at the last sample
    xs = [ln.get_xdata() for ln in axes["side"].lines[3:]]
    assert xs[2][0] == pytest.approx(single["ankle_x"].iloc[0])
    assert xs[-3][1] == pytest.approx(single["knee_x"].iloc[-1])


def test_ski_points_along_its_glide_and_strides_are_selected(single, strides):
    p = leg_points(single, ski_length=2.0)
    d = p["ski_tip"] - p["ski_tail"]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 2.0)
    np.testing.assert_allclose(d[:, 1] / d[:, 0], np.tan(0.3))
    q = leg_points(strides)                                 # default: the last stride
    assert q["time"].min() == pytest.approx(2 * 0.59)
    r = leg_points(strides, strides=[2], ski_heading=0.3)   # a right stride: the heading mirrored
    d = r["ski_tip"][0] - r["ski_tail"][0]
    assert np.arctan2(d[1], d[0]) == pytest.approx(-0.3)
    with pytest.raises(ParameterError, match="not in the results"):
        leg_points(strides, strides=[7])
    with pytest.raises(ParameterError, match="columns"):
        leg_points(single.drop(columns=["knee_x"]))


def test_gif_is_written_valid_with_many_frames_small_and_reproducible(strides, tmp_path):
    path = leg_animation_gif(strides, tmp_path / "leg.gif", fps=12, n_frames=20)
    data = open(path, "rb").read()
    assert data[:4] == b"GIF8" and len(data) < 2_000_000
    with Image.open(path) as im:
        assert im.n_frames == 20 and im.size == (800, 500)
        assert abs(im.info["duration"] - 1000 / 12) <= 10       # GIF delays are in 10 ms units
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(19)
        last = np.asarray(im.convert("RGB"))
    assert np.any(first != last)                            # the leg moves
    again = leg_animation_gif(strides, tmp_path / "again.gif", fps=12, n_frames=20)
    assert open(again, "rb").read() == data                 # no timestamps
    with pytest.raises(ParameterError, match="n_frames"):
        leg_animation_gif(strides, tmp_path / "bad.gif", n_frames=1)


def test_func_animation_saves_headless_with_the_stock_pillow_writer(single, tmp_path):
    anim = leg_animation(single, n_frames=4, dpi=40)
    out = tmp_path / "stock.gif"
    anim.save(out, writer=PillowWriter(fps=5))
    with Image.open(out) as im:
        assert im.n_frames == 4


def test_report_writes_the_sequence_and_embeds_the_animation(tmp_path):
    from skatesim.analysis import analyze
    from skatesim.io.native import read_trial
    from skatesim.report.ski import write_ski_report
    from skatesim.virtual.examples import example_path

    a = analyze(read_trial(example_path("ski-skating-bruzzo2013")), model="ski-leg-forward", overrides={"strides": 2},
                h=1e-2)
    for j in ("ankle", "knee", "hip"):          # the forward model writes the joints for the stick figure
        assert {f"{j}_x", f"{j}_y", f"{j}_z"} <= set(a.results.columns)
    shank = a.results[["knee_x", "knee_y", "knee_z"]].to_numpy() - a.results[["ankle_x", "ankle_y", "ankle_z"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(shank, axis=1), 0.5, rtol=1e-6)
    paths = write_ski_report(tmp_path, a.summary, a.results, a.measured, a.inputs)
    names = [os.path.basename(p) for p in paths]
    assert "fig_ski_sequence.png" in names and names[-1] == "report.html"
    gif = tmp_path / "ski_animation.gif"
    assert gif.read_bytes()[:4] == b"GIF8" and gif.stat().st_size < 2_000_000
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "data:image/gif;base64," in html and "Leg sequence (Bruzzo et al. (Sports Engineering) Fig. 17)" in html
