#!/usr/bin/env python3
"""The preview's frame-time governor on this machine (issue 14): does a moving view hold the target,
and does a still one return to full quality?

Runs build/bin/stereocast-preview under xvfb-run with --target-ms T, auto-rotation on for the first
MOVING frames (then Space stops it), --frame-log, and reads the log. Per target it reports the
median GPU frame time of the moving frames after the first SETTLE (the governor's own measure, the
renderer's timestamps; on lavapipe the CPU time of the dispatches), its ratio to the target, how
often the scale changed after settling, and how many frames after the stop the view was back at
full quality. Prints a Markdown table (and writes it with --markdown FILE).
Usage:
  bench/governor.py [--volume head-ct|phantom|FILE] [--scale 0.5] [--targets 100,200]
                    [--moving 120] [--still 30] [--settle 30] [--markdown FILE]
"""
import argparse, csv, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
HEAD = os.path.join(ROOT, "..", "shared", "data", "ct_head_invesalius_0051", "ct0051_head_256x256x108_int16.nhdr")


def run(volume, scale, target, moving, still, out):
    keys = "." * (moving - 1) + " "  # Space on frame `moving`: rotation stops
    log = os.path.join(out, f"frames-{target:g}.csv")
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 2400x1400x24", os.path.join(ROOT, "build", "bin", "stereocast-preview"),
           "--volume", volume, "--scale", str(scale), "--target-ms", str(target), "--frames", str(moving + still),
           "--keys", keys, "--frame-log", log, "--present", "immediate"]
    env = dict(os.environ, LP_NUM_THREADS=os.environ.get("LP_NUM_THREADS", "2"))
    print(f"governor: target {target:g} ms, {moving + still} frames ...", file=sys.stderr, flush=True)
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"stereocast-preview failed ({r.returncode}):\n{r.stderr}")
    with open(log) as f:
        return list(csv.DictReader(f))


def summarise(rows, target, full, moving, settle):
    rows = [r for r in rows if float(r["gpu_ms"]) > 0]
    steady = [r for r in rows if settle <= int(r["frame"]) < moving]
    ms = [float(r["gpu_ms"]) for r in steady]
    wall = [float(r["wall_ms"]) for r in steady]
    scales = [float(r["scale"]) for r in steady]
    changes = sum(1 for a, b in zip(scales, scales[1:]) if a != b)
    after = [r for r in rows if int(r["frame"]) >= moving]
    back = next((int(r["frame"]) - moving for r in after
                 if abs(float(r["scale"]) - full) < 1e-9 and float(r["step_factor"]) == 1.0), None)
    median = statistics.median(ms)
    return {"target": target, "median": median, "ratio": median / target, "wall": statistics.median(wall),
            "scale": statistics.median(scales), "changes": changes, "frames": len(ms), "back": back}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--volume", default="head-ct")
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--targets", default="100,200")
    ap.add_argument("--moving", type=int, default=120)
    ap.add_argument("--still", type=int, default=30)
    ap.add_argument("--settle", type=int, default=30)
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench", "governor"))
    ap.add_argument("--markdown")
    a = ap.parse_args()
    volume = HEAD if a.volume == "head-ct" else a.volume
    if a.volume == "head-ct" and not os.path.exists(HEAD):
        sys.exit(f"{HEAD}: not found (../shared/data); pass --volume phantom")
    os.makedirs(a.out, exist_ok=True)
    lines = ["| target (ms) | median GPU frame (ms) | ratio | median wall frame (ms) | median scale | "
             "scale changes after settling | frames to full quality when still |", "|---|---|---|---|---|---|---|"]
    for t in [float(x) for x in a.targets.split(",")]:
        s = summarise(run(volume, a.scale, t, a.moving, a.still, a.out), t, a.scale, a.moving, a.settle)
        lines.append(f"| {t:g} | {s['median']:.1f} | {s['ratio']:.2f} | {s['wall']:.1f} | {s['scale']:.3f} | "
                     f"{s['changes']} in {s['frames']} | {s['back'] if s['back'] is not None else 'never'} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
