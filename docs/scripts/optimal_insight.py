"""Regenerate the numbers of docs/optimal.md (insight questions, power sweep).

Run: python docs/scripts/optimal_insight.py [OUT.json]
Coarse settings (skatesim.optimal.insight.default_insight_settings); about
15 minutes on 2 cores.
"""

import json
import sys
import time
from dataclasses import replace

from skatesim.models.three_mass_2d import ThreeMassParams
from skatesim.optimal import insight
from skatesim.optimal.run import _params_and_initial, power_sweep

P = ThreeMassParams(mass=66.0)
S = insight.default_insight_settings()
KEYS = ("power_avg", "speed_optimal", "speed_resimulated", "stroke_time", "near_stroke_time_min",
        "near_stroke_time_max", "v_max", "extension_max", "steer_peak", "steer_rate_end", "converged",
        "iterations", "seconds", "near_seconds")


def table(rows, keys):
    keys = [k for k in keys if k in rows[0]]
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        out.append("| " + " | ".join(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |")
    return "\n".join(out)


def main(path="optimal_insight.json"):
    t0 = time.perf_counter()
    res = {}
    params, pat, v0, speed0, _ = _params_and_initial(P, "three-mass-2d", None, S, 8.6)
    res["sweep"] = power_sweep(params, pat, v0, speed0, [250 + 25 * i for i in range(9)], S)
    print("## power sweep\n" + table(res["sweep"], KEYS), flush=True)
    res["elements"] = insight.element_comparison(P, 350.0, replace(S, near_optimal=0.0))
    print("## elements\n" + table(res["elements"], ("constant",) + KEYS), flush=True)
    res["riders"] = insight.rider_comparison([("short", 1.65, 58.0), ("tall", 1.90, 80.0)], 350.0 / 66.0, S)
    print("## riders\n" + table(res["riders"], ("rider", "height", "mass", "k1") + KEYS), flush=True)
    res["fv_strong"] = power_sweep(params, pat, v0, speed0, [250, 350, 450], S,
                                   limit_kw={"f0": 60.0 * P.mass, "vmax": 9.0})
    print("## stronger force-velocity (f0 60 N/kg, vmax 9 m/s)\n" + table(res["fv_strong"], KEYS), flush=True)
    res["seconds_total"] = time.perf_counter() - t0
    with open(path, "w") as f:
        json.dump(res, f, indent=1, default=float)
    print(f"total {res['seconds_total']:.0f} s")


if __name__ == "__main__":
    main(*sys.argv[1:])
