#!/usr/bin/env python3
"""Instruction-level profile of llvmpipe's JIT code while stereocast renders (issue 11, item 6).

llvmpipe (Mesa 22.3) registers no perf map for the code it generates, so `perf report` shows bare
addresses. This tool samples a running stereocast-render with `perf record -p`, then attaches `gdb`
to copy out every anonymous executable mapping (the JIT code) and disassembles it with `objdump`.
Each sampled address is then charged to its instruction. The code is cut into functions at `ret`:
a shader's main body, and the texture functions it calls (llvmpipe calls one function per sampler,
e.g. the volume's trilinear fetch and the transfer function's lookup).

Needs perf (Debian: linux-perf), gdb and objdump (binutils), and a kernel that lets a user profile
and attach to their own processes (perf_event_paranoid <= 2, no Yama ptrace restriction). These are
developer tools, not dependencies of the product: the script says which one is missing and stops.

  LP_NUM_THREADS=2 bench/jit_profile.py --out build/bench/jit -- \\
      ../shared/data/engine/engine_256x256x128_uint8.raw.gz --tf grayscale --hmd paper \\
      --width 512 --height 512 --mode two-pass --angle 30

prints per mapping and per function the share of all samples and the function's size, the hottest
instructions, and writes the annotated disassembly to OUT/<mapping>.annotated.txt.
"""
import argparse, collections, os, re, shutil, signal, subprocess, sys, time

INSTRUCTION = re.compile(r"\s*([0-9a-f]+):\t([0-9a-f ]+)\t(.*)")


def need(tool):
    if shutil.which(tool) is None:
        sys.exit(f"jit_profile: `{tool}` is not installed (Debian: "
                 f"{ {'perf': 'linux-perf', 'gdb': 'gdb', 'objdump': 'binutils'}[tool] })")


def jit_mappings(pid):
    """Anonymous executable mappings of the process: llvmpipe's JIT code (the vdso excepted)."""
    out = []
    with open(f"/proc/{pid}/maps") as maps:
        for line in maps:
            fields = line.split()
            if len(fields) == 5 and fields[1] == "r-xp" and fields[3] == "00:00":
                lo, hi = (int(x, 16) for x in fields[0].split("-"))
                out.append((lo, hi))
    return out


def dump(pid, regions, out):
    commands = []
    for lo, hi in regions:
        commands += ["-ex", f"dump binary memory {out}/{lo:x}.bin {lo:#x} {hi:#x}"]
    subprocess.run(["gdb", "-p", str(pid), "-batch", *commands], capture_output=True, check=False)


def disassemble(path):
    text = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", path],
                          capture_output=True, text=True, check=True).stdout
    rows = []
    for line in text.splitlines():
        m = INSTRUCTION.match(line)
        if m:
            rows.append((int(m.group(1), 16), m.group(3).strip()))
    return rows


def report(regions, samples, out, top):
    total = len(samples)
    if total == 0:
        sys.exit("jit_profile: perf recorded no samples")
    counts = collections.Counter(samples)
    inside = 0
    for lo, hi in regions:
        path = f"{out}/{lo:x}.bin"
        if not os.path.exists(path):
            continue
        rows = disassemble(path)
        share = {off: 100.0 * counts.get(lo + off, 0) / total for off, _ in rows}
        region_share = sum(share.values())
        inside += region_share
        if region_share < 0.5:
            continue
        print(f"mapping {lo:x}-{hi:x}: {region_share:.1f} % of samples")
        start = 0
        for i, (off, ins) in enumerate(rows):
            if ins.startswith("ret") or i == len(rows) - 1:
                body = [(o, s) for o, s in rows if start <= o <= off]
                part = sum(share[o] for o, _ in body)
                if part >= 0.5:
                    calls = sum(1 for _, s in body if s.startswith("call"))
                    print(f"  function {start:x}-{off:x}: {part:5.1f} %  {len(body):5d} instructions, {calls} calls")
                start = off + 1
        with open(f"{out}/{lo:x}.annotated.txt", "w") as f:
            for off, ins in rows:
                f.write(f"{share[off]:6.2f} {off:6x}  {ins}\n")
        hottest = sorted(rows, key=lambda r: -share[r[0]])[:top]
        for off, ins in hottest:
            print(f"    {share[off]:5.2f} %  {off:6x}  {ins}")
    print(f"JIT code: {inside:.1f} % of {total} samples; annotated listings in {out}/")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="build/bench/jit", help="folder for the dumps and listings")
    ap.add_argument("--render", default="build/bin/stereocast-render")
    ap.add_argument("--warmup", type=float, default=10.0, help="seconds before sampling (load, compile)")
    ap.add_argument("--seconds", type=float, default=8.0, help="seconds of sampling")
    ap.add_argument("--top", type=int, default=12, help="hottest instructions shown per mapping")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="-- then stereocast-render's arguments")
    a = ap.parse_args()
    for tool in ("perf", "gdb", "objdump"):
        need(tool)
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    os.makedirs(a.out, exist_ok=True)
    # Enough frames to outlast warm-up and sampling (unless given); the process is stopped afterwards.
    extra = [x for opt, value in (("--frames", "50"), ("--repeat", "50")) if opt not in args for x in (opt, value)]
    cmd = [a.render, *args, *extra, "--out", f"{a.out}/render"]
    log = open(f"{a.out}/render.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    try:
        print(f"jit_profile: {' '.join(cmd)} (pid {proc.pid}), sampling in {a.warmup:.0f} s", file=sys.stderr)
        time.sleep(a.warmup)
        if proc.poll() is not None:
            sys.exit(f"jit_profile: stereocast-render ended early (exit {proc.returncode}); see {a.out}/render.log")
        data = f"{a.out}/perf.data"
        subprocess.run(["perf", "record", "-F", "4000", "-p", str(proc.pid), "-o", data, "--",
                        "sleep", str(a.seconds)], capture_output=True, check=True)
        regions = jit_mappings(proc.pid)
        dump(proc.pid, regions, a.out)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait()
    ips = subprocess.run(["perf", "script", "-i", data, "-F", "ip"], capture_output=True, text=True,
                         check=True).stdout.split()
    report(regions, [int(x, 16) for x in ips], a.out, a.top)


if __name__ == "__main__":
    main()
