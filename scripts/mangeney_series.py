#!/usr/bin/env python3
"""The Mangeney et al. (2010) erodible-bed series: the column of
cases/mangeney2010_incline16.toml released on slopes of 0, 10, 16, 19 and
22 degrees onto erodible layers of the beads' own material (resolved in
particles, built at rest: erodible.stress = "rest") of several thicknesses,
at dx 5 mm, each to rest on a plane long enough for it.

    python3 scripts/mangeney_series.py OUT [--talus BIN] [--jobs N]
        [--growth-rate E_S]

Runs what OUT does not hold yet (a run is done when OUT/s<slope>_e<thick>/
summary.json exists; --jobs runs at a time, one thread each); with
--growth-rate the layers are taken by that growth rate (1/m,
erodible.growth_rate: not particles, the column on the floor), in
OUT/s<slope>_e<thick>_g<E_S>. Then writes
OUT/series.csv and OUT/mangeney_series.png (runout against thickness, one
panel per slope). The runout is talus's front (the flow's particles, the
layer's counted once moved more than dx); `reach` the furthest particle of
the column's own material. docs/validation.md, "The Mangeney series".
"""

import argparse
import csv
import json
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "cases", "mangeney2010_incline16.toml")
DX = 0.005
# slope (degrees): plane length (m) and end time (s), each past the rest of
# the rigid bed's run at 5 mm with room for a longer one.
SLOPES = {0: (1.5, 3.0), 10: (2.0, 3.0), 16: (3.0, 3.0), 19: (4.0, 3.0), 22: (8.0, 8.0)}
THICKNESSES = [0.0, 0.005, 0.01, 0.02]  # m: 0, 1, 2 and 4 spacings


def name(slope, thickness, growth):
    return f"s{slope}_e{thickness:g}" + (f"_g{growth:g}" if growth and thickness > 0 else "")


def run(talus, out, growth, slope, thickness):
    folder = os.path.join(out, name(slope, thickness, growth))
    if os.path.exists(os.path.join(folder, "summary.json")):
        return
    length, end = SLOPES[slope]
    sets = {
        "numerics.slope_angle": slope,
        "domain.length": length,
        "time.end": end,
        "resolution.dx": DX,
        "output.frames": '"none"',
        "output.animation": "false",
    }
    if thickness > 0:
        sets["erodible.thickness"] = thickness
        if growth:
            sets["erodible.growth_rate"] = growth
    args = [talus, "run", CASE, "--threads", "1", "--quiet", "--out", folder]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, check=True)


def measure(out, growth, slope, thickness):
    folder = os.path.join(out, name(slope, thickness, growth))
    s = json.load(open(os.path.join(folder, "summary.json")))
    reach = 0.0
    with open(os.path.join(folder, "final.csv")) as f:
        for r in csv.DictReader(f):
            if r["material"] == "0" and r["kind"] == "soil":
                reach = max(reach, float(r["x"]))
    h = s["headline"]
    return {
        "slope_deg": slope,
        "thickness_m": thickness,
        "front_m": h["front_m"],
        "reach_m": reach,
        "entrained_m2": h.get("entrained_volume_m3", 0.0),
        "final_max_speed_m_s": h["final_max_speed_m_s"],
        "particles": s["particles"]["soil"],
        "steps": s["steps"],
        "wall_s": round(s["wall_seconds"], 1),
        "status": s["status"],
    }


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SLOPES), figsize=(3.0 * len(SLOPES), 3.2))
    for ax, slope in zip(axes, SLOPES):
        mine = sorted((r for r in rows if r["slope_deg"] == slope), key=lambda r: r["thickness_m"])
        e = [1e3 * r["thickness_m"] for r in mine]
        ax.plot(e, [r["front_m"] for r in mine], "o-", label="front")
        ax.plot(e, [r["reach_m"] for r in mine], "s--", label="column's material")
        ax.set_title(f"{slope} deg")
        ax.set_xlabel("layer (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("runout from the back wall (m)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out")
    p.add_argument("--talus", default=os.path.join(ROOT, "target", "release", "talus"))
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--growth-rate", type=float, default=None)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    runs = sorted(((s, e) for s in SLOPES for e in THICKNESSES), key=lambda r: -SLOPES[r[0]][0] * (1 + r[1]))
    with ThreadPoolExecutor(a.jobs) as pool:
        list(pool.map(lambda r: run(a.talus, a.out, a.growth_rate, *r), runs))
    rows = [measure(a.out, a.growth_rate, s, e) for s, e in runs]
    rows.sort(key=lambda r: (r["slope_deg"], r["thickness_m"]))
    tag = f"_g{a.growth_rate:g}" if a.growth_rate else ""
    with open(os.path.join(a.out, f"series{tag}.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, os.path.join(a.out, f"mangeney_series{tag}.png"))
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
