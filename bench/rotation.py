#!/usr/bin/env python3
"""Paper §4 experiment: V and DSSIM over a 50-step 360 degree rotation about y, per dataset.

Runs build/bin/stereocast-render once per dataset, layer-init and variant, reads each summary.json
and prints a Markdown table. Usage:
  bench/rotation.py [--frames 50] [--size 768] [--layer-init clear] [--datasets engine,phantom,...]
                    [--variants "layers=--mode layers;fused=--mode fused --subpixel"]
                    [--out build/bench/rotation] [--markdown FILE]
"""
import argparse, json, os, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ENGINE = os.path.join(ROOT, "..", "shared", "data", "engine", "engine_256x256x128_uint8.raw.gz")
HEAD = os.path.join(ROOT, "..", "shared", "data", "ct_head_invesalius_0051", "ct0051_head_256x256x108_int16.nhdr")
CHEST = os.path.join(ROOT, "..", "shared", "data", "ct_chest_pancreas_dicom", "series")
FILES = {"engine": ENGINE, "head-ct": HEAD, "chest-ct": CHEST}
DATASETS = {
    "engine": [ENGINE, "--tf", "grayscale"],
    "phantom": ["phantom"],
    "box": ["box", "--tf", "grayscale"],
    "marschner-lobb": ["marschner-lobb", "--size", "64", "--tf", "phantom"],
    "head-ct": [HEAD, "--tf", "ct-bone-hu"],
    "chest-ct": [CHEST, "--tf", "ct-bone-hu"],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--size", type=int, default=768)
    ap.add_argument("--hmd", default="paper")
    ap.add_argument("--layers", default="32")
    ap.add_argument("--layer-init", default="clear")
    ap.add_argument("--datasets", default="engine,phantom,box,marschner-lobb")
    ap.add_argument("--variants", default="layers=--mode layers",
                    help="';'-separated NAME=ARGS: stereocast-render arguments per variant")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench", "rotation"))
    ap.add_argument("--markdown", help="also write the table to this file")
    ap.add_argument("--extra", default="", help="extra arguments for stereocast-render")
    a = ap.parse_args()
    exe = os.path.join(ROOT, "build", "bin", "stereocast-render")
    rows = []
    for name in a.datasets.split(","):
        if name in FILES and not os.path.exists(FILES[name]):
            print(f"skipping {name}: {FILES[name]} not found", file=sys.stderr)
            continue
        variants = [v.split("=", 1) for v in a.variants.split(";") if v.strip()]
        for init in a.layer_init.split(","):
          for vname, vargs in variants:
            out = os.path.join(a.out, f"{name}-{init}-{vname}")
            cmd = [exe] + DATASETS[name] + ["--hmd", a.hmd, "--width", str(a.size), "--height", str(a.size),
                                            "--layers", a.layers, "--layer-init", init, "--frames", str(a.frames),
                                            "--out", out] + vargs.split() + a.extra.split()
            print("$ " + " ".join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd), file=sys.stderr)
            t0 = time.time()
            subprocess.run(cmd, check=True)
            s = json.load(open(os.path.join(out, "summary.json")))
            s["_name"], s["_init"], s["_wall"], s["_variant"] = name, init, time.time() - t0, vname
            rows.append(s)
    lines = [
        f"| dataset | variant | layer init | L | h (m) | DSSIM mean | DSSIM max | V (eq. 10, mean times) | V median of frames "
        f"| T_left ms | T_right ms | T_stereo ms | clear ms | cast+reproject ms | composite ms | extra MiB |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in rows:
        lines.append(
            f"| {s['_name']} | {s['_variant']} | {s['_init']} | {s['layers']} | {s['focal_length_m']:.4f} | {100*s['dssim']:.3f}% "
            f"| {100*s['dssim_max']:.3f}% | {s['speedup_v']:.3f} | {s['speedup_v_frame_median']:.3f} "
            f"| {s['t_left_ms']:.1f} | {s['t_right_ms']:.1f} | {s['t_stereo_ms']:.1f} | {s['t_clear_ms']:.1f} "
            f"| {s['t_cast_layers_ms']:.1f} | {s['t_composite_ms']:.1f} | {s.get('extra_memory_bytes', s['layer_memory_bytes'])/2**20:.1f} |")
    device = rows[0]["device"] if rows else "?"
    threads = rows[0].get("lp_num_threads", "") if rows else ""
    table = "\n".join(lines) + f"\n\nDevice: {device}" + (f", LP_NUM_THREADS={threads}" if threads else "") + "\n"
    print(table)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(table)


if __name__ == "__main__":
    main()
