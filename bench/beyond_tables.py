#!/usr/bin/env python3
"""Markdown tables from the `beyond` sweep (stereocast-profile beyond --out DIR): per dataset and
variant, V at each shading sample count with empty-space skipping off and on, the DSSIM of the
unshaded frames, and the extra memory. Usage: bench/beyond_tables.py DIR/summary.json"""
import json, sys

s = json.load(open(sys.argv[1]))
runs = s["runs"]
samples = sorted({r["shading_samples"] for r in runs})
datasets = list(dict.fromkeys(r["dataset"] for r in runs))
variants = list(dict.fromkeys(r["variant"] for r in runs))
c = s["configuration"]
print(f"Device: {s['device']}, LP_NUM_THREADS={s['lp_num_threads'] or 'unset'}, {c['resolutions'][0]}² per eye, "
      f"L = {c['layers'][0]}, {c['frames']} rotation steps, fastest of {c['repeat']} interleaved runs per frame, "
      f"medians over frames; V from the median times (eq. 10).\n")


def find(d, v, n, skip):
    for r in runs:
        if r["dataset"] == d and r["variant"] == v and r["shading_samples"] == n and r["skip_empty"] == skip:
            return r
    return None


head = " | ".join(f"V {n}" for n in samples)
print(f"| dataset | variant | {head} | V {' | V '.join(str(n) for n in samples)} (skipping) "
      f"| T_stereo {samples[0]} ms (off / skip) | DSSIM mean / max | extra device memory | shared memory |")
print("|---|---|" + "---|" * (2 * len(samples)) + "---|---|---|---|")
for d in datasets:
    base = find(d, variants[0], samples[0], False)
    print(f"| {d} | two-pass | " + " | ".join("0" for _ in samples) + " | " +
          " | ".join("0" for _ in samples) +
          f" | {base['t_left_ms']['median'] + base['t_right_ms']['median']:.1f} / "
          f"{(find(d, variants[0], samples[0], True) or base)['t_left_ms']['median'] + (find(d, variants[0], samples[0], True) or base)['t_right_ms']['median']:.1f}"
          " | — | 0 | 0 |")
    for v in variants:
        cells = []
        for skip in (False, True):
            for n in samples:
                r = find(d, v, n, skip)
                cells.append(f"{r['speedup_v']:.2f}" if r else "—")
        r0, r1 = find(d, v, samples[0], False), find(d, v, samples[0], True)
        t = f"{r0['t_stereo_ms']['median']:.1f} / " + (f"{r1['t_stereo_ms']['median']:.1f}" if r1 else "—")
        mem = r0["extra_memory_bytes"]
        print(f"| {d} | {v} | " + " | ".join(cells) + f" | {t} | {100 * r0['dssim_mean']:.3f}% / "
              f"{100 * r0['dssim_max']:.3f}% | {mem / 2**20:.1f} MiB | {r0['shared_memory_bytes']} B |")
