#!/usr/bin/python3
"""Plots a fluid.csv written by tessera_sim (cavity pressure, pump setting, valve openings and flows
against fluid time) as PNG."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MMHG_PA = 133.322


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["t_s"]) for r in rows]
    fig, (a, b, c) = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5))
    a.plot(t, [float(r["cavity_pressure_Pa"]) / MMHG_PA for r in rows], label="cavity")
    a.plot(t, [float(r["pump_pressure_Pa"]) / MMHG_PA for r in rows], "--", label="pump setting")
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
    c.set_xlabel("simulated time [s]")
    c.legend()
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
