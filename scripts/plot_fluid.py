#!/usr/bin/python3
"""Plots a fluid.csv written by tessera_sim (cavity pressure, pump setting, valve openings, flows and
cavity volume against fluid time) as PNG. Commands (pump setting, valves) are steps: each holds from
the hand-over it first appears in."""
import csv
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MMHG_PA = 133.322


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["t_s"]) for r in rows]
    fig, (a, b, c, d) = plt.subplots(4, 1, sharex=True, figsize=(7, 8))
    a.plot(t, [float(r["cavity_pressure_Pa"]) / MMHG_PA for r in rows], label="cavity")
    a.step(t, [float(r["pump_pressure_Pa"]) / MMHG_PA for r in rows], "--", where="post", label="pump setting")
    a.set_ylabel("pressure [mmHg]")
    a.legend()
    b.step(t, [float(r["inflow_open"]) for r in rows], where="post", label="inflow valve")
    b.step(t, [float(r["outflow_open"]) for r in rows], where="post", label="outflow valve")
    b.set_ylabel("opening [-]")
    b.set_ylim(-0.1, 1.1)
    b.legend()
    c.plot(t, [float(r["inflow_mL_min"]) for r in rows], label="inflow")
    c.plot(t, [float(r["outflow_mL_min"]) for r in rows], label="outflow")
    c.set_ylabel("flow [mL/min]")
    c.legend()
    d.plot(t, [float(r["cavity_volume_mL"]) for r in rows])
    d.set_ylabel("cavity volume [mL]")
    d.set_xlabel("simulated time [s]")
    # Warnings: a red line at each hand-over that had any; the title counts each kind (its text with the
    # numbers left out) and gives its first time.
    kinds = {}
    for ti, r in zip(t, rows):
        if not r["warnings"]:
            continue
        for axis in (a, b, c, d):
            axis.axvline(ti, color="r", lw=0.5, alpha=0.4)
        for w in r["warnings"].split(";"):
            kind = re.sub(r"-?[0-9][0-9.e+-]*", "#", w.strip())
            if kind:
                count, first = kinds.get(kind, (0, ti))
                kinds[kind] = (count + 1, first)
    if kinds:
        a.set_title("red lines: fluid warnings\n" + "\n".join(
            "%d x from %.2f s: %s" % (n, first, kind[:70]) for kind, (n, first) in kinds.items()), fontsize=7)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
