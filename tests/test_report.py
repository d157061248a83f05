"""Tests of skatesim.report: figures and the HTML report on synthetic data."""

from __future__ import annotations

import base64
import os
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from skatesim.report import (
    build_figures,
    fig_body_kinematics,
    fig_energy,
    fig_lateral_forces,
    fig_leg_extensions,
    fig_leg_power,
    fig_normal_forces,
    fig_top_view,
    render_report,
    write_report,
)
from skatesim.report.figures import inactive_spans, mean_forward_speed
from skatesim.report.html import _png_bytes

FS = 100.0          # Hz
N = 300             # samples
PERIOD = 0.7        # s, alternating active skate
V = 8.9             # m/s
MASS, G = 80.0, 9.81


def synthetic(seed: int = 0, *, normals: bool = True, raw_inputs: bool = True,
              measured_normals: bool = True):
    """Small synthetic trial: forward glide with sinusoidal sway."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) / FS
    active = np.where((t // PERIOD).astype(int) % 2 == 0, "l", "r")
    w = np.pi / PERIOD
    y = 0.3 * np.sin(w * t)
    res = pd.DataFrame({
        "time": t,
        "body_x": V * t + 0.05 * np.sin(2 * w * t),
        "body_y": y,
        "body_vx": V + 0.1 * np.cos(2 * w * t),
        "body_vy": 0.3 * w * np.cos(w * t),
        "body_ax": -0.4 * np.sin(2 * w * t),
        "body_ay": -0.3 * w**2 * np.sin(w * t),
    })
    is_l, is_r = active == "l", active == "r"
    phase = (t % PERIOD) / PERIOD
    push = 400.0 * np.sin(np.pi * phase) ** 2
    for side, on, sgn in (("l", is_l, 1.0), ("r", is_r, -1.0)):
        res[f"skate_{side}_x"] = V * t - 0.3 * phase
        res[f"skate_{side}_y"] = y + sgn * (0.2 + 0.6 * phase)
        res[f"skate_{side}_force_lateral"] = np.where(on, push, 0.0)
        res[f"skate_{side}_normal"] = (np.where(on, MASS * G + 0.5 * push, 0.0)
                                       if normals else np.nan)
        res[f"skate_{side}_leg_power"] = np.where(on, 500.0 * np.sin(2 * np.pi * phase), 0.0)
    res["active"] = active

    meas = res[["time", "body_x", "body_y", "body_vx", "body_vy", "body_ax", "body_ay"]].copy()
    for c in meas.columns[1:]:
        meas[c] = meas[c] + rng.normal(0.0, 0.02, N)
    if measured_normals:
        for side in "lr":
            meas[f"skate_{side}_normal"] = (res[f"skate_{side}_normal"].fillna(0.0)
                                            + rng.normal(0.0, 15.0, N))
    for c in ("skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y"):
        meas[c] = res[c] + rng.normal(0.0, 0.01, N)

    inp = pd.DataFrame({"time": t})
    for side in "lr":
        inp[f"skate_{side}_u"] = -0.2 + 0.4 * phase
        inp[f"skate_{side}_v"] = 0.2 + 0.6 * phase
        inp[f"skate_{side}_steer"] = 0.15 * np.sin(np.pi * phase)
        if raw_inputs:
            for q in ("u", "v", "steer"):
                inp[f"skate_{side}_{q}_meas"] = inp[f"skate_{side}_{q}"] + rng.normal(0.0, 0.01, N)

    summary = {
        "model": "three-mass-2d",
        "trial": "rider1 <synthetic>",
        "parameters": {
            "mass": {"value": MASS, "unit": "kg", "source": "--set"},
            "alpha": {"value": 0.78, "unit": "-", "source": "Schwab et al. Table 1 (rider 1)"},
            "k1": {"value": 0.22, "unit": "kg/m", "source": "Schwab et al. Table 1 (rider 1)"},
            "mu": {"value": 0.0046, "unit": "-", "source": "paper default"},
            "g": {"value": G, "unit": "m/s^2", "source": "standard gravity"},
        },
        "metrics": {
            "J_min": 0.0012,
            "variables": {
                "body_x": {"E": 0.01, "R": 0.08, "rmse": 0.1, "characteristic": 7.1, "unit": "m"},
                "body_vx": {"E": 0.02, "R": 0.18, "rmse": 0.2, "characteristic": 8.9,
                            "unit": "m/s"},
            },
        },
        "mean_speed": V,
        "mean_speed_kmh": V * 3.6,
        "strokes": [
            {"side": "l", "t_start": 0.0, "t_end": 0.7, "duration": 0.7, "work_leg": 120.0,
             "power_avg": 160.0, "power_peak": 480.0},
            {"side": "r", "t_start": 0.7, "t_end": 1.4, "duration": 0.7, "work_leg": 118.0,
             "power_avg": 158.0, "power_peak": 470.0},
        ],
        "energy": {"work_legs": 900.0, "work_air": -700.0, "work_ice": -150.0,
                   "switch_loss": -30.0, "delta_kinetic": 20.0, "residual": 0.001},
        "switching": {"method": "contact (lift-off)", "times": [0.7, 1.4, 2.1, 2.8]},
        "warnings": ["lean angle missing on right skate: normal force <set to NaN>"],
        "diagnostics": {"constraint_residual_max": 1e-12, "step": 0.01, "n_steps": 300},
    }
    return summary, res, meas, inp


@pytest.fixture(autouse=True, scope="module")
def _low_dpi():
    """Render report PNGs at low resolution: keeps the suite fast."""
    import skatesim.report.html as html_mod
    old = html_mod._DPI
    html_mod._DPI = 20
    yield
    html_mod._DPI = old


@pytest.fixture(scope="module")
def full_report(tmp_path_factory, _low_dpi):
    """The complete synthetic report, written once for several tests."""
    summary, res, meas, inp = synthetic()
    out = tmp_path_factory.mktemp("report") / "rep"
    paths = write_report(out, summary, res, meas, inp)
    return out, paths, (out / "report.html").read_text(encoding="utf-8")


def _labels(ax):
    return [ln.get_label() for ln in ax.get_lines()]


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def test_inactive_spans_tile_time_axis():
    t = np.arange(10) * 0.1
    active = np.array(list("lllrrrrlll"))
    sl = inactive_spans(t, active, "l")
    sr = inactive_spans(t, active, "r")
    assert sl == [pytest.approx((0.25, 0.65))]
    assert sr == [pytest.approx((0.0, 0.25)), pytest.approx((0.65, 0.9))]
    # left and right spans together cover the whole record exactly once
    assert sum(b - a for a, b in sl + sr) == pytest.approx(t[-1] - t[0])


def test_mean_forward_speed_from_displacement():
    _, res, meas, _ = synthetic()
    # body_x = V t + small periodic term, over 2.99 s
    expected = (res.body_x.iloc[-1] - res.body_x.iloc[0]) / (res.time.iloc[-1])
    assert mean_forward_speed(res, meas) == pytest.approx(expected)
    assert abs(mean_forward_speed(res) - V) < 0.05


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------
def test_leg_extensions_panels_lines_and_shading():
    _, res, _, inp = synthetic()
    fig = fig_leg_extensions(inp, res)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 6
    n_switches = int((res.active.to_numpy()[1:] != res.active.to_numpy()[:-1]).sum())
    for k, ax in enumerate(fig.axes):
        assert _labels(ax) == ["parametrised", "measured"]
        # gray inactive spans: left inactive 2 spans, right inactive 3 spans (5 switches)
        n_spans = len(ax.patches)
        assert n_spans == (2 if k % 2 == 0 else 3)
    assert n_switches == 4
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert "u" in ylabels[0] and "[m]" in ylabels[0]
    assert "θ" in ylabels[4] and "[rad]" in ylabels[4]
    # degrees on the secondary axis of the steer panels
    assert any("deg" in c.get_ylabel() for c in fig.axes[4].child_axes)


def test_leg_extensions_without_raw_samples():
    _, res, _, inp = synthetic(raw_inputs=False)
    fig = fig_leg_extensions(inp, res)
    assert len(fig.axes) == 6
    assert all(_labels(ax) == ["parametrised"] for ax in fig.axes)


def test_body_kinematics_detrends_x():
    _, res, meas, _ = synthetic()
    fig = fig_body_kinematics(res, meas)
    assert len(fig.axes) == 6
    ax_x = fig.axes[0]
    assert "bar{v}" in ax_x.get_ylabel() and "trend removed" in ax_x.get_ylabel()
    assert _labels(ax_x) == ["measured", "simulated"]
    sim = ax_x.get_lines()[1].get_ydata()
    # the trend V*t (~27 m over the record) is gone; what remains is the 0.05 m wobble
    assert np.ptp(sim) < 0.2
    units = [ax.get_ylabel() for ax in fig.axes[1:]]
    assert units == ["y [m]", "ẋ [m/s]", "ẏ [m/s]", "ẍ [m/s²]", "ÿ [m/s²]"]
    # colours as in the paper: simulated black, measured gray
    assert ax_x.get_lines()[1].get_color() == "black"


def test_body_kinematics_without_measured():
    _, res, _, _ = synthetic()
    fig = fig_body_kinematics(res, None)
    assert len(fig.axes) == 6
    assert all(_labels(ax) == ["simulated"] for ax in fig.axes)


def test_normal_forces_with_sum_and_body_weight():
    _, res, meas, _ = synthetic()
    fig = fig_normal_forces(res, meas, mass=MASS, g=G)
    assert len(fig.axes) == 3
    for ax in fig.axes:
        assert any(lab.startswith("body weight") for lab in _labels(ax))
        bw = [ln for ln in ax.get_lines() if ln.get_label().startswith("body weight")][0]
        assert bw.get_ydata()[0] == pytest.approx(MASS * G)
    sum_ax = fig.axes[2]
    assert "measured left + right" in _labels(sum_ax)
    meas_sum = [ln for ln in sum_ax.get_lines() if ln.get_label() == "measured left + right"][0]
    np.testing.assert_allclose(meas_sum.get_ydata(),
                               meas.skate_l_normal + meas.skate_r_normal)
    assert "Normal" in fig.get_suptitle() or "normal" in fig.get_suptitle()


def test_normal_forces_fall_back_to_lateral():
    _, res, meas, _ = synthetic(normals=False, measured_normals=False)
    fig = fig_normal_forces(res, meas, mass=MASS)
    assert len(fig.axes) == 2
    assert "Lateral" in fig.get_suptitle() and "no normal" in fig.get_suptitle()


def test_lateral_forces_and_leg_power():
    _, res, _, _ = synthetic()
    for fn, unit in ((fig_lateral_forces, "[N]"), (fig_leg_power, "[W]")):
        fig = fn(res)
        assert len(fig.axes) == 2
        for ax, side in zip(fig.axes, ("left", "right")):
            assert f"{side} skate" in _labels(ax)
            assert unit in ax.get_ylabel()
            assert len(ax.patches) >= 2    # inactive shading
        assert fig.axes[0].get_xlabel() == "" and fig.axes[1].get_xlabel() == "time [s]"


def test_top_view_skate_tracks_have_gaps_when_inactive():
    _, res, meas, _ = synthetic()
    fig = fig_top_view(res, meas)
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert {"body (simulated)", "body (measured)", "left skate track",
            "right skate track"} <= set(lines)
    assert lines["body (measured)"].get_linestyle() == "--"
    for side, code in (("left", "l"), ("right", "r")):
        y = np.asarray(lines[f"{side} skate track"].get_ydata(), dtype=float)
        inactive = res.active.to_numpy() != code
        assert np.all(np.isnan(y[inactive]))
        assert not np.any(np.isnan(y[~inactive]))
    assert "stretched" in ax.get_ylabel()


def test_energy_bars_in_order():
    summary, *_ = synthetic()
    fig = fig_energy(summary)
    ax = fig.axes[0]
    heights = [p.get_height() for p in ax.patches]
    e = summary["energy"]
    assert heights == pytest.approx([e["work_legs"], e["work_air"], e["work_ice"],
                                     e["switch_loss"], e["delta_kinetic"], e["residual"]])
    assert [t.get_text() for t in ax.get_xticklabels()][0] == "legs"
    assert "[J]" in ax.get_ylabel()
    # empty summary still gives a figure
    assert len(fig_energy({}).axes) == 1


# --------------------------------------------------------------------------
# HTML report
# --------------------------------------------------------------------------
def test_report_contents(full_report):
    summary, res, meas, inp = synthetic()
    page = full_report[2]
    assert page.startswith("<!DOCTYPE html>")
    for name, p in summary["parameters"].items():
        row = re.search(rf"<tr><td>{name}</td>.*?</tr>", page)
        assert row, name
        assert p["source"].replace("(", "(") in row.group(0)
    assert "1.200e-03" in page or "0.0012" in page          # J_min
    # warnings, escaped and shown before the tables
    assert "&lt;set to NaN&gt;" in page and "<set to NaN>" not in page
    assert page.index("Warnings") < page.index("<h2>Parameters")
    assert "rider1 &lt;synthetic&gt;" in page
    n_fig = len(build_figures(summary, res, meas, inp))
    assert n_fig == 7
    assert page.count("<img ") == n_fig
    assert page.count('src="data:image/png;base64,') == n_fig
    assert page.count("<figcaption>") == n_fig
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page)
    assert "http" not in text.lower()
    assert re.findall(r'(?:src|href)="([^"]*)"', text) == [""] * n_fig
    assert "<link" not in page and "<script" not in page
    # tables: strokes, energy, metrics
    assert "peak power [W]" in page and "480" in page
    assert "work by air drag" in page and "-700" in page
    assert "characteristic value" in page and "7.1" in page
    # embedded images decode as PNG
    first = re.search(r'base64,([^"]+)"', page).group(1)
    assert base64.b64decode(first)[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_with_missing_optional_inputs():
    summary, res, meas, inp = synthetic(normals=False, raw_inputs=False,
                                        measured_normals=False)
    del summary["energy"]
    del summary["warnings"]
    del summary["strokes"]
    page = render_report(summary, res, meas, inp, title="Minimal & plain")
    assert "Minimal &amp; plain" in page
    assert "Energy balance" not in page and "Warnings" not in page
    assert page.count("<img ") == 6
    assert "no normal forces" in page.lower()
    # nearly nothing at all
    page = render_report({}, None, None, None)
    assert "<img" not in page and "<h1>skatesim report</h1>" in page


def test_write_report(full_report):
    out, paths, page = full_report
    names = sorted(p.split("/")[-1] for p in paths)
    assert names == sorted(["report.html", "fig_leg_extensions.png", "fig_body_kinematics.png",
                            "fig_normal_forces.png", "fig_lateral_forces.png",
                            "fig_leg_power.png", "fig_top_view.png", "fig_energy.png"])
    for p in paths:
        data = open(p, "rb").read()
        assert len(data) > 500
        if p.endswith(".png"):
            assert data[:4] == b"\x89PNG"
    # the PNG files are exactly the images embedded in the page
    png = (out / "fig_top_view.png").read_bytes()
    assert base64.b64encode(png).decode("ascii") in page
    # reproducible: no timestamps, rendering again gives the same bytes
    summary, res, meas, _ = synthetic()
    assert _png_bytes(fig_top_view(res, meas)) == png
    assert render_report(summary, None, None, None) == render_report(summary, None, None, None)


def test_import_is_headless_and_side_effect_free():
    code = ("import sys, io, skatesim.report as r; "
            "r.fig_energy({'energy': {'work_legs': 1.0}}).savefig(io.BytesIO(), format='png'); "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'; "
            "print(sorted(r.__all__))")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert "render_report" in out.stdout
