#!/usr/bin/python3
"""Plots a wrench.csv written by tessera_sim (tool height and contact force against time) as PNG."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["t_s"]) for r in rows]
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    a.plot(t, [1e3 * float(r["tool_z_m"]) for r in rows], label="z")
    a.plot(t, [1e3 * float(r["tool_x_m"]) for r in rows], label="x")
    a.set_ylabel("tool position [mm]")
    a.legend()
    for axis in "xyz":
        b.plot(t, [float(r["force_%s_N" % axis]) for r in rows], label="F" + axis)
    b.set_ylabel("force on tool, tool frame [N]")
    b.set_xlabel("simulated time [s]")
    b.legend()
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
