#!/usr/bin/python3
"""Plots bench_vision_tracking's CSV: estimated vs true tip depth per method (as the seed paper's
Fig. 4) for each sequence, and |3D error| per frame.

    scripts/plot_tracking.py vision_tracking.csv out.png

Needs matplotlib (Debian: python3-matplotlib).
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = [("vp", "vanishing point (A3)"), ("b1", "apparent width (B1)"),
           ("width", "apparent width (B3)"), ("fused", "fused"),
           ("filtered", "fused + temporal filter")]


def main(path, out):
    rows = [r for r in csv.DictReader(open(path)) if r["found"] == "1"]
    sequences = list(dict.fromkeys(r["sequence"] for r in rows))
    fig, axes = plt.subplots(2, len(sequences), figsize=(5 * len(sequences), 8), squeeze=False)
    for col, seq in enumerate(sequences):
        rs = [r for r in rows if r["sequence"] == seq]
        z_true = [1e3 * float(r["true_z_m"]) for r in rs]
        frame = [int(r["frame"]) for r in rs]
        ax, ax_err = axes[0][col], axes[1][col]
        for key, label in METHODS:
            z = [1e3 * float(r[key + "_z_m"]) for r in rs]
            ax.plot(z_true, z, ".", ms=3, label=label)
            err = [1e3 * sum((float(r[key + "_" + c + "_m"]) - float(r["true_" + c + "_m"])) ** 2
                             for c in "xyz") ** 0.5 for r in rs]
            ax_err.plot(frame, err, "-", lw=0.8, label=label)
        lo, hi = min(z_true), max(z_true)
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="ideal")
        ax.set_title(seq)
        ax.set_xlabel("true Z [mm]")
        ax.set_ylabel("estimated Z [mm]")
        ax_err.set_xlabel("frame")
        ax_err.set_ylabel("|3D error| [mm]")
        ax_err.set_yscale("log")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
