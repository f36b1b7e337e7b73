#!/usr/bin/env python3
"""Markdown table of a fidelity sweep (stereocast-profile fidelity ... --out DIR): per dataset, size,
shading and variant, DSSIM mean/max, the holes figure (lit reference pixels off by > 0.25, mean/max;
> 0.1 mean), the hybrid mode's re-cast share of the eye's pixels and V, with the goals of issue 11 marked (mean DSSIM <= 0.5 %, max <= 1 %, holes <= 0.5 %).
Usage: bench/fidelity_tables.py DIR/summary.json"""
import json
import sys


def main():
    s = json.load(open(sys.argv[1]))
    print(f"Device: {s['device']}, LP_NUM_THREADS={s['lp_num_threads']}, profile {s['hmd']}, "
          f"{s['configuration']['frames']} frames of the turn.\n")
    print("| dataset | size | shading | variant | DSSIM mean / max | holes > 0.25 mean / max | > 0.1 mean "
          "| re-cast | V | goals |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in s["runs"]:
        recast = f"{100 * r['recast_share']:.2f} %" if r.get("mode") == "hybrid" else "—"
        ok = r["dssim_mean"] <= 0.005 and r["dssim_max"] <= 0.01 and r["holes_25_max"] <= 0.005
        print(f"| {r['dataset']} | {r['width']}×{r['height']} | {r['shading']} | {r['variant']} "
              f"| {100 * r['dssim_mean']:.3f} / {100 * r['dssim_max']:.3f} % "
              f"| {100 * r['holes_25']:.3f} / {100 * r['holes_25_max']:.3f} % | {100 * r['holes_10']:.3f} % "
              f"| {recast} | {r['speedup_v']:.2f} | {'met' if ok else '**missed**'} |")


if __name__ == "__main__":
    main()
