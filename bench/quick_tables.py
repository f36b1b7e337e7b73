#!/usr/bin/env python3
"""Markdown tables from a stereocast-profile summary.json (used for docs/results.md).
Usage: bench/quick_tables.py build/profile-quick/summary.json"""
import json, sys

s = json.load(open(sys.argv[1]))
print(f"Device: {s['device']} ({s['driver']}), LP_NUM_THREADS={s['lp_num_threads'] or 'unset'}, "
      f"layer init {s['layer_init']}, {s['configuration']['frames']} rotation steps, "
      f"fastest of {s['configuration']['repeat']} interleaved runs per frame, medians over frames.\n")
print("| dataset | size | L | shading | extra samples | T_left ms | T_right ms | T_stereo ms [min–max] "
      "| clear | cast+reproject | composite | V (medians) | V (median of frames) | DSSIM mean | DSSIM max |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in s["runs"]:
    st = r["t_stereo_ms"]
    print(f"| {r['dataset']} | {r['width']}² | {r['layers']} | {r['shading']} | {r['shading_samples']} "
          f"| {r['t_left_ms']['median']:.1f} | {r['t_right_ms']['median']:.1f} "
          f"| {st['median']:.1f} [{st['min']:.1f}–{st['max']:.1f}] | {r['t_clear_ms']['median']:.1f} "
          f"| {r['t_cast_layers_ms']['median']:.1f} | {r['t_composite_ms']['median']:.1f} | {r['speedup_v']:.3f} "
          f"| {r['speedup_v_frames']['median']:.3f} | {100 * r['dssim_mean']:.3f}% | {100 * r['dssim_max']:.3f}% |")
if s.get("overhead"):
    print("\n| size | L | clear ms | composite ms | layer MiB (allocation) |")
    print("|---|---|---|---|---|")
    for r in s["overhead"]:
        print(f"| {r['width']}² | {r['layers']} | {r['t_clear_ms']:.2f} | {r['t_composite_ms']:.2f} "
              f"| {r['layer_memory_bytes'] / 2**20:.1f} |")
