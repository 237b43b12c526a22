#!/usr/bin/env python3
"""Writes sample_data/benchmarks/olufsen_9_vessel/: the Olufsen group's own 9-vessel test case of
their C solver with Fortran structured trees, as given in hepaflow's solver issue (vessel lengths and
radii, stiffness, structured-tree parameters, p0, period and the inflow's mean and range). The
reference code takes 70.1 s on one core for it; bench/bench_solver times hepaflow on the same case.

The group's inflow file is not public: the waveform here is synthetic (a systolic half-sine up to
264 mL/s, a backflow dip down to -26 mL/s, a diastolic run-off) with the stated mean, 67.7 mL/s, and
period, 0.7 s. Run from the repository root.
"""
import json
import math
import pathlib

OUT = pathlib.Path("sample_data/benchmarks/olufsen_9_vessel")
PERIOD_S = 0.7
MEAN_ML_S = 67.7
# (length cm, radius cm), uniform tubes; parent -> daughters 0 -> 1, 2; 1 -> 3, 4; 3 -> 5, 6; 5 -> 7, 8.
VESSELS = [(4.07, 1.10), (1.95, 0.95), (1.23, 0.25), (1.94, 0.88), (20.23, 0.25), (3.67, 0.37),
           (15.17, 0.59), (20.23, 0.30), (17.22, 0.25)]
CHILDREN = {0: [1, 2], 1: [3, 4], 3: [5, 6], 5: [7, 8]}
R_MIN_CM = {2: 0.08, 4: 0.0005, 6: 0.08, 7: 0.05, 8: 0.001}  # per terminal, in the order


def inflow(t):
    systole, dip, start = 0.28, 0.08, 0.36
    if t < systole:
        return 264.0 * math.sin(math.pi * t / systole)
    if t < systole + dip:
        return -26.0 * math.sin(math.pi * (t - systole) / dip)
    if t < start:
        return 0.0
    # Diastolic run-off scaled so that the period's mean is MEAN_ML_S.
    area_so_far = 264.0 * systole * 2 / math.pi - 26.0 * dip * 2 / math.pi
    peak = (MEAN_ML_S * PERIOD_S - area_so_far) / ((PERIOD_S - start) * 2 / math.pi)
    return peak * math.sin(math.pi * (t - start) / (PERIOD_S - start))


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    parents = {d: p for p, ds in CHILDREN.items() for d in ds}
    vessels = []
    x = 0.0
    for i, (length, radius) in enumerate(VESSELS):
        vessels.append({"id": i, "parent": parents.get(i), "children": CHILDREN.get(i, []), "length": length,
                        "radius_in": radius, "radius_out": radius, "radius_sd": 0.0, "points": []})
    network = {"format": "hepaflow-network", "version": 1, "name": "olufsen_9_vessel", "length_unit": "cm",
               "frame": "LPS",
               "provenance": "the Olufsen group's 9-vessel test case of its C/Fortran solver (hepaflow solver issue)",
               "vessels": vessels}
    (OUT / "network.json").write_text(json.dumps(network, indent=1) + "\n")
    n = 700
    rows = ["# synthetic systemic inflow for the olufsen_9_vessel benchmark (scripts/make_olufsen_benchmark.py):",
            f"# mean {MEAN_ML_S} mL/s, range -26 to 264 mL/s, one period T = {PERIOD_S} s; the last row is at t = T",
            "# units: t_s in seconds, q_ml_per_s in mL/s", "t_s,q_ml_per_s"]
    for k in range(n + 1):
        t = PERIOD_S * k / n
        rows.append(f"{t:.6f},{inflow(t % PERIOD_S) if k < n else inflow(0.0):.6f}")
    (OUT / "inflow.csv").write_text("\n".join(rows) + "\n")
    params = [
        "# The Olufsen group's 9-vessel test case (hepaflow solver issue): Eh/r0 = 2e8 exp(-35 r0) + 4e5 for",
        "# the vessels and the structured trees, alpha 0.9, beta 0.6, lrr 50, p0 65 mmHg, T = 0.7 s, and",
        "# per-terminal r_min. Units as in docs/formats.md (CGS, pressures in mmHg).",
        "[blood]", "density_g_per_cm3 = 1.055", "viscosity_g_per_cm_s = 0.049", "",
        "[wall]", 'law = "olufsen"', "k1_g_per_cm_s2 = 2e8", "k2_per_cm = -35.0", "k3_g_per_cm_s2 = 4e5",
        "p0_mmHg = 65.0", "",
        "[flow]", f"period_s = {PERIOD_S}", 'profile = "stokes"', "",
        "[outlet]", 'kind = "structured_tree"', "alpha = 0.9", "beta = 0.6", "lrr = 50.0",
        "ks1_g_per_cm_s2 = 2e8", "ks2_per_cm = -35.0", "ks3_g_per_cm_s2 = 4e5", "",
        "[numerics]", "points_per_cm = 10.0", ""]
    for vessel, r_min in R_MIN_CM.items():
        params += [f"[terminals.{vessel}]", f"r_min_cm = {r_min}", ""]
    (OUT / "params.toml").write_text("\n".join(params))


if __name__ == "__main__":
    main()
