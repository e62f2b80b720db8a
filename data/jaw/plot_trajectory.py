#!/usr/bin/python3
"""Plots a jaw_task CSV: the sagittal (y, z) path of the lower mid-incisor in the skull frame and of the
anterior hyoid tip (the seed paper's Fig. 4 view), plus the interincisal gap over time.
Usage: /usr/bin/python3 plot_trajectory.py <task.csv> <out.png>"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(src, dst):
    rows = list(csv.DictReader(open(src)))
    col = lambda k: [float(r[k]) * 1e3 for r in rows]
    t = [float(r["t_s"]) for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.5))
    a.plot(col("incisor_y_m"), col("incisor_z_m"), "b-", label="lower mid-incisor (skull frame)")
    a.plot(col("hyoid_skull_y_m"), col("hyoid_skull_z_m"), "r-", label="hyoid tip (skull frame)")
    a.plot(col("incisor_y_m")[:1], col("incisor_z_m")[:1], "ko", label="start")
    a.set_xlabel("anterior y [mm]")
    a.set_ylabel("superior z [mm]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(True)
    a.legend(fontsize=8)
    a.set_title("sagittal paths")
    b.plot(t, col("gap_m"), "b-", label="interincisal gap")
    b.plot(t, [z - col("hyoid_z_m")[0] for z in col("hyoid_z_m")], "r-", label="hyoid height change (world)")
    b.set_xlabel("time [s]")
    b.set_ylabel("[mm]")
    b.grid(True)
    b.legend(fontsize=8)
    fig.suptitle(src.split("/")[-1])
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
