#!/usr/bin/env python3
"""stereocast against VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper) on the same CPU.

One run measures both, in alternating blocks: stereocast-render (two-pass, layers or fused, timed by
GPU timestamps, which on lavapipe are the CPU wall time of each dispatch) and VTK rendering both
eyes offscreen through EGL (wall time of vtkRenderWindow.Render per eye). Everything VTK needs is
taken from stereocast's summary.json, so the two match: resolution, field of view, eye positions
(+-e/2), near plane h, volume placement (centre depth, scale to the bounding radius, rotation about
y per frame), sample distance (step_m), transfer function (the same JSON: colour and opacity
points, opacity per reference step = half the smallest voxel, as stereocast's opacity correction),
no shading, black background. Both use LP_NUM_THREADS / --threads CPU threads.

Set up once (PyPI's vtk wheel; nothing is installed system-wide):
  python3 -m venv .vtkenv && .vtkenv/bin/pip install vtk numpy
Run:
  LP_NUM_THREADS=2 .vtkenv/bin/python bench/vtk_compare.py [--size 512] [--frames 8] [--modes layers,fused]
writes build/bench/vtk/{table.md,results.json,vtk_left.png,vtk_right.png} and prints the table.
"""
import argparse, gzip, json, os, re, statistics, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ENGINE = os.path.join(ROOT, "..", "shared", "data", "engine", "engine_256x256x128_uint8.raw.gz")

try:
    import numpy as np
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy
except ImportError as e:  # the comparison is optional: say how to get it
    sys.exit(f"vtk_compare.py: {e}; set up with: python3 -m venv .vtkenv && .vtkenv/bin/pip install vtk numpy")


def load_raw(path):
    """A raw volume named like NAME_XxYxZ_uint8.raw[.gz]: (array z,y,x, dims, spacing)."""
    m = re.search(r"_(\d+)x(\d+)x(\d+)_(uint8|uint16)\.raw", os.path.basename(path))
    if not m:
        sys.exit(f"vtk_compare.py: {path}: the name does not give XxYxZ_uint8|uint16")
    dims = tuple(int(v) for v in m.groups()[:3])
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rb") as f:
        data = np.frombuffer(f.read(), dtype=np.uint8 if m.group(4) == "uint8" else "<u2")
    if data.size != dims[0] * dims[1] * dims[2]:
        sys.exit(f"vtk_compare.py: {path}: {data.size} voxels, the name says {dims}")
    return data, dims, (1.0, 1.0, 1.0), 255.0 if m.group(4) == "uint8" else 65535.0


def load_tf(name):
    p = name if os.path.exists(name) else os.path.join(ROOT, "config", "tf", name + ".json")
    return json.load(open(p))


def run_stereocast(args, out):
    exe = os.path.join(ROOT, "build", "bin", "stereocast-render")
    subprocess.run([exe] + args + ["--out", out, "--quiet"], check=True)
    return json.load(open(os.path.join(out, "summary.json")))


class VtkStereo:
    """Both eyes of a stereocast frame, rendered by vtkFixedPointVolumeRayCastMapper."""

    def __init__(self, summary, data, dims, spacing, full_scale, tf, threads):
        self.s = summary
        w, h = summary["width"], summary["height"]
        extent = np.array(dims, float) * np.array(spacing)
        r = summary["volume_radius_m"]
        scale = r / (0.5 * np.linalg.norm(extent))
        img = vtk.vtkImageData()
        img.SetDimensions(*dims)
        img.SetSpacing(*(np.array(spacing) * scale))
        # stereocast's texture spans the whole extent; VTK's points are voxel centres.
        img.SetOrigin(*(-0.5 * extent * scale + 0.5 * np.array(spacing) * scale))
        img.GetPointData().SetScalars(numpy_to_vtk(data, deep=True))
        color, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
        for p in tf["points"]:
            x = p["value"] * full_scale
            color.AddRGBPoint(x, *p["color"])
            opacity.AddPoint(x, p["alpha"])
        prop = vtk.vtkVolumeProperty()
        prop.SetColor(color)
        prop.SetScalarOpacity(opacity)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        # stereocast's TF opacity holds per half of the smallest voxel (step factor 1).
        prop.SetScalarOpacityUnitDistance(0.5 * min(spacing) * scale)
        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetInputData(img)
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetLockSampleDistanceToInputSpacing(0)
        mapper.SetSampleDistance(summary["step_m"])
        mapper.SetImageSampleDistance(1.0)
        mapper.SetNumberOfThreads(threads)
        self.volume = vtk.vtkVolume()
        self.volume.SetMapper(mapper)
        self.volume.SetProperty(prop)
        self.ren = vtk.vtkRenderer()
        self.ren.SetBackground(0, 0, 0)
        self.ren.AddVolume(self.volume)
        self.win = vtk.vtkRenderWindow()
        self.win.SetOffScreenRendering(1)
        self.win.SetSize(w, h)
        self.win.AddRenderer(self.ren)
        t = summary["tangents"]["left"]
        if abs(t["left"] + t["right"]) > 1e-6 or abs(t["up"] + t["down"]) > 1e-6:
            sys.exit("vtk_compare.py: use a symmetric profile (--hmd paper): VTK's camera is set up symmetric here")
        self.view_angle = 2.0 * np.degrees(np.arctan(t["up"]))

    def render_eye(self, eye, angle):
        e = self.s["eye_distance_m"]
        x = -0.5 * e if eye == 0 else 0.5 * e
        tr = vtk.vtkTransform()
        tr.Translate(*self.s["volume_center_m"])
        tr.RotateY(angle)
        self.volume.SetUserTransform(tr)
        cam = self.ren.GetActiveCamera()
        cam.SetPosition(x, 0, 0)
        cam.SetFocalPoint(x, 0, 1)
        cam.SetViewUp(0, -1, 0)  # stereocast's eye space has y down
        cam.SetViewAngle(self.view_angle)
        cam.SetClippingRange(self.s["focal_length_m"], 100.0)
        t0 = time.perf_counter()
        self.win.Render()
        return (time.perf_counter() - t0) * 1000.0

    def image(self):
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(self.win)
        grab.SetInputBufferTypeToRGB()
        grab.Update()
        im = grab.GetOutput()
        d = im.GetDimensions()
        return vtk_to_numpy(im.GetPointData().GetScalars()).reshape(d[1], d[0], -1)[::-1]


def write_png(path, rgb):
    im = vtk.vtkImageData()
    im.SetDimensions(rgb.shape[1], rgb.shape[0], 1)
    im.GetPointData().SetScalars(numpy_to_vtk(np.ascontiguousarray(rgb[::-1]).reshape(-1, rgb.shape[2])))
    w = vtk.vtkPNGWriter()
    w.SetFileName(path)
    w.SetInputData(im)
    w.Write()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--volume", default=ENGINE)
    ap.add_argument("--tf", default="grayscale")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=8, help="steps of a 360 degree turn")
    ap.add_argument("--blocks", type=int, default=2, help="alternating stereocast / VTK blocks")
    ap.add_argument("--modes", default="layers,fused", help="stereocast stereo modes to time")
    ap.add_argument("--extra", default="", help="extra stereocast-render arguments (e.g. --skip-empty)")
    ap.add_argument("--threads", type=int, default=int(os.environ.get("LP_NUM_THREADS", "2")))
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench", "vtk"))
    a = ap.parse_args()
    if not os.path.exists(a.volume):
        sys.exit(f"vtk_compare.py: {a.volume} not found")
    os.environ.setdefault("LP_NUM_THREADS", str(a.threads))
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(a.threads)
    os.makedirs(a.out, exist_ok=True)
    common = [a.volume, "--tf", a.tf, "--hmd", "paper", "--width", str(a.size), "--height", str(a.size),
              "--frames", str(a.frames)] + a.extra.split()
    data, dims, spacing, full = load_raw(a.volume)
    tf = load_tf(a.tf)

    times = {m: [] for m in a.modes.split(",")}
    times.update({"two-pass left": [], "two-pass right": [], "vtk left": [], "vtk right": []})
    summary, vtk_stereo = None, None
    for block in range(a.blocks):
        for mode in a.modes.split(","):
            print(f"[block {block + 1}/{a.blocks}] stereocast {mode}", file=sys.stderr)
            s = run_stereocast(common + ["--mode", mode, "--repeat", "3"], os.path.join(a.out, "sc-" + mode))
            summary = summary or s
            for f in s["per_frame"]:
                times[mode].append(f["t_stereo_ms"])
                times["two-pass left"].append(f["t_left_ms"])
                times["two-pass right"].append(f["t_right_ms"])
        if vtk_stereo is None:
            vtk_stereo = VtkStereo(summary, data, dims, spacing, full, tf, a.threads)
            vtk_stereo.render_eye(0, 0.0)  # warm-up
        print(f"[block {block + 1}/{a.blocks}] VTK {a.frames} frames x 2 eyes", file=sys.stderr)
        for f in range(a.frames):
            angle = 360.0 * f / a.frames
            for eye, key in ((0, "vtk left"), (1, "vtk right")):
                times[key].append(vtk_stereo.render_eye(eye, angle))
                if block == 0 and f == 0:
                    write_png(os.path.join(a.out, f"vtk_{key.split()[1]}.png"), vtk_stereo.image())
            sys.stderr.write(f"\r  frame {f + 1}/{a.frames}")
        sys.stderr.write("\n")

    med = {k: statistics.median(v) for k, v in times.items()}
    vtk_both = med["vtk left"] + med["vtk right"]
    rows = [("VTK vtkFixedPointVolumeRayCastMapper, both eyes", vtk_both),
            ("stereocast two-pass (both eyes ray cast)", med["two-pass left"] + med["two-pass right"])]
    rows += [(f"stereocast {m} (stereo frame)", med[m]) for m in a.modes.split(",")]
    lines = ["| renderer | time per stereo frame (median) | relative to VTK |", "|---|---|---|"]
    lines += [f"| {name} | {t:.1f} ms | {t / vtk_both:.2f} |" for name, t in rows]
    note = (f"\n{os.path.basename(a.volume)}, {a.size}x{a.size} per eye, {a.frames} steps of a turn, {a.blocks} "
            f"alternating blocks, {a.threads} CPU threads each; stereocast on {summary['device']} "
            f"(GPU timestamps), VTK {vtk.vtkVersion.GetVTKVersion()} offscreen (wall time of Render per eye).\n")
    table = "\n".join(lines) + "\n" + note
    print(table)
    open(os.path.join(a.out, "table.md"), "w").write(table)
    json.dump({"medians_ms": med, "samples_ms": times, "size": a.size, "frames": a.frames, "threads": a.threads,
               "vtk_version": vtk.vtkVersion.GetVTKVersion(), "device": summary["device"]},
              open(os.path.join(a.out, "results.json"), "w"), indent=2)


if __name__ == "__main__":
    main()
