#!/usr/bin/python3
"""Pareto plot of a benchmark sweep CSV (bench/harness/sweep.hpp): error vs cost per point, one colour
per value of --group (a knob column), the non-dominated points joined as the Pareto front.

usage: /usr/bin/python3 bench/plot_sweep.py tissue_sweep.csv [--group material] [--out tissue_sweep.png]
Needs python3-matplotlib (Debian)."""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--group", default="material")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    rows = [r for r in csv.DictReader(open(a.csv)) if r["stable"] == "1"]
    pts = [(float(r["cost_ms"]), float(r["error"]), r.get(a.group, "")) for r in rows]
    pts = [p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1]) and p[1] > 0]
    fig, ax = plt.subplots(figsize=(7, 5))
    for g in sorted({p[2] for p in pts}):
        xs = [p[0] for p in pts if p[2] == g]
        ys = [p[1] for p in pts if p[2] == g]
        ax.scatter(xs, ys, label=f"{a.group}={g}", s=18)
    front, best = [], math.inf
    for c, e, _ in sorted(pts):
        if e < best:
            front.append((c, e))
            best = e
    if front:
        ax.plot([f[0] for f in front], [f[1] for f in front], "k-", lw=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost [ms per step, one core]")
    unit = rows[0]["error_unit"] if rows else ""
    ax.set_ylabel(f"error [{unit}]")
    ax.set_title(rows[0]["sweep"] if rows else a.csv)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    out = a.out or a.csv.rsplit(".", 1)[0] + ".png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out} ({len(pts)} points, {len(front)} on the front)")


if __name__ == "__main__":
    main()
