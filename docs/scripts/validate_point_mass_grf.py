"""Accuracy of point-mass-grf on virtual markerless trials it has not seen (docs/validation.md).

Run: python docs/scripts/validate_point_mass_grf.py   (about 2 minutes on 2 cores)
"""

import time

import numpy as np

from skatesim.grf.ga import GASettings
import skatesim
from skatesim.virtual.markerless import MarkerlessPattern, make_markerless_trial

CASES = [  # (mass kg, height m, speed m/s, keypoint noise m, seed)
    (80.0, 1.80, 12.0, 0.005, 101),
    (72.0, 1.75, 11.0, 0.005, 102),
    (88.0, 1.86, 12.5, 0.005, 103),
    (80.0, 1.80, 12.0, 0.010, 104),
]

print("mass  speed noise | J_UO %   J_O %  reduction % | force RMS %BW UO -> O (N_l L_l N_r L_r) "
      "| events max |err| samples (on, off) | GA s")
for mass, height, speed, noise, seed in CASES:
    trial, truth = make_markerless_trial(mass=mass, height=height, pattern=MarkerlessPattern(speed=speed),
                                         noise=noise, seed=seed, name=f"v{seed}")
    t0 = time.perf_counter()
    a = skatesim.analyze(trial, model="point-mass-grf", optimize=True, ga=GASettings(seed=0), workers=2)
    wall = time.perf_counter() - t0
    s = a.summary
    uo, o = s["approaches"]["unoptimized"], s["approaches"]["optimized"]
    fe = lambda ap: [ap["force_error_vs_measured"][c]["rmse_pct_bw"] for c in  # noqa: E731
                     ("skate_l_normal", "skate_l_lateral", "skate_r_normal", "skate_r_lateral")]
    rate = trial.metadata["sample_rate"]
    on = [abs(d["t_on"] - tr.curve_on) * rate for d, tr in zip(s["strokes"], truth.strokes)
          if not d["truncated"] or d["t_on"] > trial.time[0]]
    off = [abs(d["t_off"] - tr.curve_off) * rate for d, tr in zip(s["strokes"], truth.strokes)
           if d["t_off"] < trial.time[-1]]
    print(f"{mass:4.0f} {speed:5.1f} {1000 * noise:3.0f}mm | {uo['J']:7.3g} {o['J']:7.3g} "
          f"{s['error_reduction_percent']:8.2f} | "
          + " ".join(f"{u:4.1f}->{v:4.1f}" for u, v in zip(fe(uo), fe(o)))
          + f" | {max(on):4.1f} {max(off):4.1f} | {s['genetic_algorithm']['time_s']:5.1f} ({wall:.0f} total)")
    print("      all-component RMS %BW: UO {:.1f}, O {:.1f}".format(
        uo["force_error_vs_measured"]["all"]["rmse_pct_bw"], o["force_error_vs_measured"]["all"]["rmse_pct_bw"]))
