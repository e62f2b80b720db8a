#!/usr/bin/python3
"""Plots a wrench.csv written by tessera_sim as PNG: the tool tip's position (world frame), the contact
force on the tool (tool frame: z along the shaft towards the tip) with its magnitude, and the contact
(tissue nodes touching the tool, deepest penetration) against simulated time."""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["t_s"]) for r in rows]
    col = {k: [float(r[k]) for r in rows] for k in rows[0] if k != "t_s"}
    fig, (a, b, c) = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    for axis in "xyz":
        a.plot(t, [1e3 * v for v in col["tool_%s_m" % axis]], label=axis)
    a.set_ylabel("tool tip, world frame [mm]")
    a.legend(loc="upper left")
    for axis in "xyz":
        b.plot(t, col["force_%s_N" % axis], lw=0.8, label="F" + axis)
    magnitude = [math.sqrt(x * x + y * y + z * z) for x, y, z in zip(col["force_x_N"], col["force_y_N"], col["force_z_N"])]
    b.plot(t, magnitude, "k", lw=0.8, label="|F|")
    b.set_ylabel("force on tool, tool frame [N]")
    b.legend(loc="upper left")
    c.step(t, col["contacts"], where="post", label="nodes in contact")
    c.set_ylabel("nodes in contact")
    d = c.twinx()
    d.plot(t, [1e3 * v for v in col["max_penetration_m"]], "C3", lw=0.8)
    d.set_ylabel("deepest penetration [mm]", color="C3")
    c.set_xlabel("simulated time [s]")
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
