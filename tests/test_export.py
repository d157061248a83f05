"""Exports for a lab (skatesim.io.export): OpenSim .mot + ExternalLoads, TRC, C3D.

The OpenSim files are read back with the ``opensim`` package itself (Storage,
TimeSeriesTable, ExternalLoads and an ExternalForce applied in a model), in a
separate Python process (tests/opensim_readback.py: the opensim and casadi
wheels cannot share one, and this process may hold casadi already), the
C3D with ezc3d and the TRC with skatesim's reader. Expected values are derived
here from results.csv with an independent rotation (project x forward, y left,
z up -> OpenSim x forward, y up, z right) and, for two-mass-3d, checked against
Newton's second law on the model's own accelerations.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.errors import MissingSignalError, ParameterError
from skatesim.io.export import export_results, parse_formats

G_AXES = ("x", "y", "z")
READBACK = Path(__file__).with_name("opensim_readback.py")


def opensim_readback(command, *args):
    """Run tests/opensim_readback.py ``command args...`` in a fresh interpreter and return its JSON.

    Skips when ``opensim`` is not installed (looked up without importing it: importing it here
    would break casadi in this process, and casadi would break it). Anything failing inside
    OpenSim fails the test with OpenSim's stderr.
    """
    if importlib.util.find_spec("opensim") is None:
        pytest.skip("opensim is not installed (pip install opensim, or the 'test' extras)")
    cmd = [sys.executable, str(READBACK), command, *map(str, args)]
    try:
        # OpenSim writes opensim.log into its working folder: keep it beside the files read.
        cwd = Path(args[0]).resolve().parent if args else None
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=cwd)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"opensim_readback {command} timed out after {e.timeout} s; stderr:\n{e.stderr or ''}")
    if p.returncode != 0:
        pytest.fail(f"opensim_readback {command} {' '.join(map(str, args))} failed (exit {p.returncode}); "
                    f"OpenSim's stderr:\n{p.stderr}")
    try:
        out = json.loads(p.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"opensim_readback {command} printed no JSON; stdout:\n{p.stdout[:2000]}\nstderr:\n{p.stderr}")
    assert out.pop("foreign_modules") == []  # the helper imported opensim alone
    return out


_MOT_READS = {}  # path -> read-back: the slow two-mass tests read the same file, once per module


def mot_table(path):
    """(labels, (n, n_columns) data) of a .mot as opensim.TimeSeriesTable reads it, plus the whole read-back."""
    key = str(path)
    if key not in _MOT_READS:
        _MOT_READS[key] = opensim_readback("mot", path)
    rb = _MOT_READS[key]
    data = np.array(rb["data"], dtype=float).reshape(len(rb["time"]), len(rb["labels"]))  # a fresh copy
    return list(rb["labels"]), data, rb


def opensim_axes(x, y, z):
    """Independent of the module: OpenSim (x fwd, y up, z right) from project (x fwd, y left, z up)."""
    return np.column_stack([x, z, -np.asarray(y)])


def _run(base, example, model, t1=None):
    from skatesim.analysis import analyze, write_analysis
    from skatesim.io.native import read_trial
    from skatesim.virtual.examples import example_path

    trial = read_trial(example_path(example))
    if t1 is not None:
        trial = trial.slice(0.0, t1)
    d = base / model
    write_analysis(analyze(trial, model=model), d, report=False)
    files = export_results(d, "mot,trc,c3d", out=base / f"{model}_x")
    return dict(dir=d, out=base / f"{model}_x", files=files, results=pd.read_csv(d / "results.csv"),
                summary=json.loads((d / "summary.json").read_text()))


@pytest.fixture(scope="module")
def grf(tmp_path_factory):
    """point-mass-grf on the markerless example (about 1 s), exported in all formats."""
    return _run(tmp_path_factory.mktemp("export_grf"), "speed-skating-markerless", "point-mass-grf")


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    """two-mass-3d on 1.5 s of the 3D example, exported (slow in a fresh process: the model's
    equations are generated with sympy on first use)."""
    return _run(tmp_path_factory.mktemp("export_two"), "speed-skating-3d", "two-mass-3d", t1=1.5)


def grf_expected(r):
    """Ice force (given) and blade-midpoint point of each skate of point-mass-grf (project frame)."""
    res = r["results"]
    raw = pd.read_csv(r["summary"]["source"])  # the example trial: m, project frame
    exp = {}
    for s in "lr":
        mid = [np.interp(res["time"], raw["time"], (raw[f"{s}_blade_front_{a}"] + raw[f"{s}_blade_back_{a}"]) / 2)
               for a in G_AXES]
        exp[s] = dict(force=res[[f"skate_{s}_force_{a}" for a in G_AXES]].to_numpy(), point=np.column_stack(mid))
    return exp


def two_mass_expected(res):
    """Ice force and point on each skate of two-mass-3d (project frame), from the model page's definitions."""
    exp = {}
    for s, sign in (("l", 1.0), ("r", -1.0)):
        psi = res[f"skate_{s}_steer"].to_numpy()
        t = np.column_stack([np.cos(psi), np.sin(psi)])
        n_out = sign * np.column_stack([-np.sin(psi), np.cos(psi)])
        fh = res[f"skate_{s}_force_lateral"].to_numpy()[:, None] * -n_out \
            + res[f"skate_{s}_force_friction"].to_numpy()[:, None] * t
        exp[s] = dict(force=np.column_stack([fh, res[f"skate_{s}_force_vertical"]]),
                      point=res[[f"skate_{s}_x", f"skate_{s}_y", f"skate_{s}_z"]].to_numpy())
    return exp


RUNS = ["grf", pytest.param("two", marks=pytest.mark.slow)]


def expected(r):
    return two_mass_expected(r["results"]) if r["summary"]["model"] == "two-mass-3d" else grf_expected(r)


@pytest.mark.parametrize("run", RUNS)
def test_mot_read_by_opensim_matches_results_in_opensim_axes(run, request):
    r = request.getfixturevalue(run)
    res = r["results"]
    mot = r["out"] / "skate_forces.mot"
    labels, data, rb = mot_table(mot)  # Storage: size, n_labels, in_degrees; TimeSeriesTable: the rest
    assert rb["size"] == len(res)
    assert rb["n_labels"] == 19  # time + 2 skates x (force 3, point 3, torque 3)
    assert not rb["in_degrees"]
    head = mot.read_text().split("endheader")[0]
    assert f"nRows={len(res)}" in head and "nColumns=19" in head and "version=1" in head
    time = np.array(rb["time"])
    np.testing.assert_allclose(time, res["time"], rtol=0, atol=1e-12)
    exp = expected(r)
    for s in "lr":
        f = opensim_axes(*exp[s]["force"].T)
        p = opensim_axes(*exp[s]["point"].T)
        got_f = data[:, [labels.index(f"skate_{s}_force_v{a}") for a in G_AXES]]
        got_p = data[:, [labels.index(f"skate_{s}_force_p{a}") for a in G_AXES]]
        got_t = data[:, [labels.index(f"skate_{s}_torque_{a}") for a in G_AXES]]
        np.testing.assert_allclose(got_f, f, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got_p, p, rtol=0, atol=1e-12)
        assert not got_t.any()
        # The ice holds the skater up: OpenSim +y (up) on a loaded skate, never down.
        loaded = np.linalg.norm(got_f, axis=1) > 100
        assert loaded.any() and (got_f[loaded, 1] > 0).all()


@pytest.mark.slow
def test_two_mass_lateral_force_points_to_the_midline_in_opensim(two):
    """On the active right skate the ice pushes toward the midline, to the athlete's left: OpenSim -z."""
    res = two["results"]
    labels, data, _ = mot_table(two["out"] / "skate_forces.mot")
    for s, sign in (("r", -1.0), ("l", 1.0)):
        on = (res["active"] == s).to_numpy() & (res[f"skate_{s}_force_lateral"].to_numpy() > 50) \
            & (np.abs(res[f"skate_{s}_steer"].to_numpy()) < 0.5)
        assert on.sum() > 10
        assert (sign * data[on, labels.index(f"skate_{s}_force_vz")] > 0).all()


@pytest.mark.slow
def test_exported_forces_obey_newton_on_the_model_accelerations(two):
    """Sum of the exported ice forces = m_B a_B + m_S a_S + k1 |v_B| v_B (horizontal) and the weight
    plus m_B z''_B (vertical): the directions (steer, inward normal, friction) are physically right."""
    res, par = two["results"], two["summary"]["parameters"]
    m, eta, k1, g = (par[k]["value"] for k in ("mass", "eta", "k1", "g"))
    labels, data, _ = mot_table(two["out"] / "skate_forces.mot")
    total = sum(data[:, [labels.index(f"skate_{s}_force_v{a}") for a in G_AXES]] for s in "lr")
    # back to the project frame by hand: x = x_o, y = -z_o, z = y_o
    fx, fy, fz = total[:, 0], -total[:, 2], total[:, 1]
    mb = (1 - eta) * m
    act = res["active"].to_numpy()
    a_s = np.where(act[:, None] == "l", res[["skate_l_ax", "skate_l_ay"]].to_numpy(),
                   res[["skate_r_ax", "skate_r_ay"]].to_numpy())
    v = res[["body_vx", "body_vy"]].to_numpy()
    rhs = mb * res[["body_ax", "body_ay"]].to_numpy() + eta * m * a_s + k1 * np.hypot(*v.T)[:, None] * v
    err = np.abs(np.column_stack([fx, fy]) - rhs).max()
    assert err < 1e-5 * m * g, err
    np.testing.assert_allclose(fz, mb * (g + res["body_az"].to_numpy()) + eta * m * g, rtol=0, atol=1e-6 * m * g)


@pytest.mark.parametrize("run", RUNS)
def test_external_loads_applied_by_opensim_give_the_results(run, request):
    r = request.getfixturevalue(run)
    res = r["results"]
    rows = np.linspace(0, len(res) - 1, 12).astype(int)
    times = [float(res["time"].iloc[i]) for i in rows]
    # OpenSim loads the file, attaches each force to a model with calcn_l / calcn_r bodies on free
    # joints (the .mot as data source), initSystem()s it and evaluates the forces at these times
    rb = opensim_readback("loads", r["out"] / "external_loads.xml", *map(repr, times))
    assert rb["data_file"] == "skate_forces.mot"
    assert rb["size"] == 2 and len(rb["forces"]) == 2
    for f in rb["forces"]:
        s = f["name"][-1]
        assert f["name"] == f"skate_{s}"
        assert f["applied_to_body"] == f"calcn_{s}"
        assert f["force_expressed_in_body"] == "ground" and f["point_expressed_in_body"] == "ground"
        assert (f["force_identifier"], f["point_identifier"], f["torque_identifier"]) == (
            f"skate_{s}_force_v", f"skate_{s}_force_p", f"skate_{s}_torque_")
    exp = expected(r)
    worst = 0.0
    for s in "lr":
        at = rb["at"][f"skate_{s}"]
        fo = opensim_axes(*exp[s]["force"].T)
        po = opensim_axes(*exp[s]["point"].T)
        for k, i in enumerate(rows):
            got_f = np.array(at["force"][k])
            got_p = np.array(at["point"][k])
            worst = max(worst, np.abs(got_f - fo[i]).max())
            np.testing.assert_allclose(got_p, po[i], rtol=0, atol=1e-9)
    assert worst < 1e-6, worst


@pytest.mark.parametrize("run", RUNS)
def test_trc_reads_back_into_the_project_frame(run, request):
    from skatesim.io.trc import read_trc
    r = request.getfixturevalue(run)
    res = r["results"]
    trc = r["out"] / "paths.trc"
    header = trc.read_text().splitlines()[:3]
    assert header[1].split("\t")[4] == "Units" and header[2].split("\t")[4] == "mm"
    trial = read_trc(trc, frame="opensim")
    # the file's Time column: t0 + i / DataRate; results.csv prints 9 significant digits
    table = pd.read_csv(trc, sep="\t", skiprows=5, header=None)
    np.testing.assert_allclose(table[1], res["time"], rtol=0, atol=1e-8)
    np.testing.assert_array_equal(table[0], np.arange(1, len(res) + 1))
    exp = expected(r)
    for p in [c[:-2] for c in res.columns if c.endswith("_x") and r["summary"]["column_units"][c] == "m"]:
        for a in G_AXES:
            want = res[f"{p}_{a}"].to_numpy() if f"{p}_{a}" in res else np.zeros(len(res))  # planar: z = 0
            np.testing.assert_allclose(trial[f"{p}_{a}"], want, rtol=0, atol=1e-9)
    for s in "lr":  # the load points are markers too
        np.testing.assert_allclose(np.column_stack([trial[f"skate_{s}_{a}"] for a in G_AXES]), exp[s]["point"],
                                   rtol=0, atol=1e-9)


@pytest.mark.parametrize("run", RUNS)
def test_c3d_points_and_analogs_read_by_ezc3d(run, request):
    ezc3d = pytest.importorskip("ezc3d")
    r = request.getfixturevalue(run)
    res = r["results"]
    rate = 1.0 / np.median(np.diff(res["time"]))
    c = ezc3d.c3d(str(r["out"] / "trial.c3d"))
    prm = c["parameters"]
    assert prm["POINT"]["UNITS"]["value"] == ["mm"]
    assert math.isclose(prm["POINT"]["RATE"]["value"][0], rate, rel_tol=1e-6)
    assert math.isclose(prm["ANALOG"]["RATE"]["value"][0], rate, rel_tol=1e-6)
    labels = prm["POINT"]["LABELS"]["value"]
    pts = c["data"]["points"]
    assert pts.shape[2] == len(res)
    exp = expected(r)
    for s in "lr":
        # float32 storage: ~1e-4 mm on values of ~10^4 mm
        np.testing.assert_allclose(pts[:3, labels.index(f"skate_{s}"), :], exp[s]["point"].T * 1000.0,
                                   rtol=0, atol=2e-3)
    j = labels.index("body" if "body_x" in res else "com")
    p = "body" if "body_x" in res else "com"
    np.testing.assert_allclose(pts[:3, j, :], res[[f"{p}_x", f"{p}_y", f"{p}_z"]].to_numpy().T * 1000.0
                               if f"{p}_z" in res else np.vstack([res[f"{p}_x"] * 1000, res[f"{p}_y"] * 1000,
                                                                   np.zeros(len(res))]), rtol=0, atol=2e-3)
    alabels = prm["ANALOG"]["LABELS"]["value"]
    aunits = prm["ANALOG"]["UNITS"]["value"]
    an = c["data"]["analogs"][0]
    for s in "lr":
        for k, a in enumerate(G_AXES):
            i = alabels.index(f"skate_{s}_force_{a}")
            assert aunits[i] == "N"
            np.testing.assert_allclose(an[i], exp[s]["force"][:, k], rtol=1e-6, atol=1e-3)
            i = alabels.index(f"skate_{s}_point_{a}")
            assert aunits[i] == "m"
            np.testing.assert_allclose(an[i], exp[s]["point"][:, k], rtol=1e-6, atol=1e-6)
            assert aunits[alabels.index(f"skate_{s}_torque_{a}")] == "N m"
    assert prm["SKATESIM"]["FRAME"]["value"] == ["x forward, y left, z up"]


def planar_results(tmp_path, rows=None):
    """A hand-made three-mass-2d-style results folder with known forces."""
    df = pd.DataFrame(rows or {
        "time": [0.0, 0.01, 0.02],
        "body_x": [0.0, 0.1, 0.2], "body_y": [0.0, 0.0, 0.0],
        "skate_l_x": [-0.1, 0.0, 0.1], "skate_l_y": [0.3, 0.3, 0.3],
        "skate_r_x": [-0.1, 0.0, 0.1], "skate_r_y": [-0.3, -0.3, -0.3],
        "skate_l_steer": [0.0, 0.0, 0.0], "skate_r_steer": [-0.3, -0.3, -0.3],
        "skate_l_force_lateral": [100.0, 100.0, 0.0], "skate_r_force_lateral": [0.0, 0.0, 200.0],
        "skate_l_force_friction": [-3.0, -3.0, 0.0], "skate_r_force_friction": [0.0, 0.0, -3.0],
        "active": ["l", "l", "r"],
    })
    d = tmp_path / "planar"
    d.mkdir()
    df.to_csv(d / "results.csv", index=False)
    (d / "summary.json").write_text(json.dumps({"model": "three-mass-2d", "parameters": {
        "mass": {"value": 70.0, "unit": "kg"}, "g": {"value": 9.81, "unit": "m/s^2"}}}))
    return d


def read_mot(path):
    text = path.read_text().split("endheader\n", 1)[1]
    from io import StringIO
    return pd.read_csv(StringIO(text), sep="\t")


def test_planar_model_forces_by_hand(tmp_path):
    """Left skate straight ahead, lateral 100 N toward the midline = project -y = OpenSim +z; friction
    -3 N backward along the blade; vertical m g while active. Right skate steered 0.3 rad outward."""
    d = planar_results(tmp_path)
    export_results(d, "mot")
    mot = read_mot(d / "skate_forces.mot")
    row0 = mot.iloc[0]
    assert [row0[f"skate_l_force_v{a}"] for a in G_AXES] == pytest.approx([-3.0, 70 * 9.81, 100.0], abs=1e-12)
    assert [row0[f"skate_l_force_p{a}"] for a in G_AXES] == pytest.approx([-0.1, 0.0, -0.3], abs=1e-12)
    assert [row0[f"skate_r_force_v{a}"] for a in G_AXES] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    row2 = mot.iloc[2]
    # right blade steered outward: heading (cos 0.3, -sin 0.3); toward the midline is the blade's left,
    # (sin 0.3, cos 0.3) in project (x, y); friction -3 N along the heading
    c, s = math.cos(0.3), math.sin(0.3)
    fx = 200 * s + (-3.0) * c
    fy = 200 * c + (-3.0) * (-s)
    assert [row2[f"skate_r_force_v{a}"] for a in G_AXES] == pytest.approx([fx, 70 * 9.81, -fy], abs=1e-9)
    assert row2["skate_l_force_vy"] == 0.0
    assert opensim_readback("mot", d / "skate_forces.mot")["size"] == 3  # opensim.Storage reads it


def test_ski_inverse_force_of_the_ski_on_the_leg_at_the_ankle(tmp_path):
    d = tmp_path / "ski"
    d.mkdir()
    pd.DataFrame({"time": [0.0, 0.002], "force_propulsive": [10.0, 12.0], "force_lateral": [-50.0, -40.0],
                  "force_vertical": [700.0, 710.0], "ankle_x": [0.0, 0.01], "ankle_y": [0.2, 0.2],
                  "ankle_z": [0.05, 0.05], "hip_x": [0.1, 0.11], "hip_y": [0.0, 0.0], "hip_z": [0.9, 0.9]}
                 ).to_csv(d / "results.csv", index=False)
    (d / "summary.json").write_text(json.dumps({"model": "ski-leg-inverse", "settings": {"side": "r"}}))
    export_results(d, "mot,trc")
    mot = read_mot(d / "skate_forces.mot")
    assert [mot[f"ski_r_force_v{a}"].iloc[1] for a in G_AXES] == [12.0, 710.0, 40.0]
    assert [mot[f"ski_r_force_p{a}"].iloc[0] for a in G_AXES] == [0.0, 0.05, -0.2]
    assert "<applied_to_body>calcn_r</applied_to_body>" in (d / "external_loads.xml").read_text()


def test_errors_are_one_clear_line(tmp_path, capsys):
    with pytest.raises(ParameterError, match="unknown export format.*'xyz'.*mot, trc, c3d"):
        parse_formats("mot,xyz")
    d = planar_results(tmp_path)
    assert main(["export", str(d), "--format", "osim"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'osim'" in err
    glide = tmp_path / "glide"
    glide.mkdir()
    (glide / "glide.csv").write_text("time,speed\n0,9\n")
    assert main(["export", str(glide)]) == 2
    assert "no results.csv" in capsys.readouterr().err
    # paths without forces (like ski-leg-forward): mot names what is missing, trc still works
    nf = tmp_path / "noforce"
    nf.mkdir()
    pd.DataFrame({"time": [0.0, 0.01, 0.01, 0.02], "com_x": [0.0, 0.1, 0.1, 0.2], "com_y": [0.0] * 4,
                  "com_z": [1.0] * 4, "push_force": [1.0, 2.0, 0.0, 1.0]}).to_csv(nf / "results.csv", index=False)
    (nf / "summary.json").write_text(json.dumps({"model": "ski-leg-forward"}))
    with pytest.raises(MissingSignalError, match="no skate or ski force"):
        export_results(nf, "mot", out=tmp_path / "never")
    assert not (tmp_path / "never").exists()
    written = export_results(nf, "trc")
    from skatesim.io.trc import read_trc
    tr = read_trc(written[0], frame="opensim")
    assert tr.n_samples == 3  # the repeated touch-down time is one frame


def test_cli_export_and_analyze_export(tmp_path, capsys):
    d = planar_results(tmp_path)
    assert main(["export", str(d), "--format", "trc,mot", "--out", str(tmp_path / "lab")]) == 0
    assert sorted(p.name for p in (tmp_path / "lab").iterdir()) == ["external_loads.xml", "paths.trc",
                                                                     "skate_forces.mot"]
    out = tmp_path / "an"
    assert main(["analyze", "--model", "point-mass-grf", "--example", "speed-skating-markerless", "--no-report",
                 "--out", str(out), "--export", "mot,c3d"]) == 0
    assert {"skate_forces.mot", "external_loads.xml", "trial.c3d", "results.csv"} <= {p.name for p in out.iterdir()}
    assert main(["analyze", "--out", str(tmp_path / "bad"), "--export", "pdf"]) == 2
    assert not (tmp_path / "bad").exists()  # refused before any work


def test_opensim_readback_runs_beside_casadi(tmp_path):
    """The situation of a pytest-xdist worker that ran skatesim's optimal-technique code first: casadi
    is loaded here, where opensim could no longer be imported; the read-back still works."""
    pytest.importorskip("casadi", exc_type=ImportError)  # absent, or broken by an in-process opensim
    d = planar_results(tmp_path)
    export_results(d, "mot")
    assert "casadi" in sys.modules and "opensim" not in sys.modules
    rb = opensim_readback("mot", d / "skate_forces.mot")
    assert rb["size"] == 3 and rb["labels"][0] == "skate_l_force_vx"
