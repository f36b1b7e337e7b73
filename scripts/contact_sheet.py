#!/usr/bin/env python3
"""The first look of every shared dataset: stereocast-render with no options but the size on each
volume of ../shared/data, the left eyes tiled into one contact sheet, and a markdown table of what
the first look chose (modality and why, transfer function, window, shading, framing).

Usage: scripts/contact_sheet.py [BIN_DIR] [OUT_DIR]   (defaults: build/bin, docs/first-look)
Writes OUT_DIR/contact-sheet.png and OUT_DIR/first-look.md; prints progress per dataset."""
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

DATASETS = [
    ("head CT", "ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr"),
    ("chest CT (DICOM)", "ct_chest_pancreas_dicom/series"),
    ("headsq CT", "ct_head_vtk_headsq/quarter.nhdr"),
    ("CT_small (DICOM)", "dicom_single/CT_small.dcm"),
    ("engine", "engine/engine_256x256x128_uint8.nhdr"),
    ("walnut micro-CT", "microct_walnut/walnut.nhdr"),
    ("ch2 MRI", "mri_brain/ch2.nii.gz"),
    ("MNI152 MRI", "mri_brain/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"),
    ("FLAIR MRI", "mri_brain/FLAIR.nrrd"),
    ("head MR (MetaImage)", "mri_head_vtk_small/HeadMRVolume.mhd"),
    ("MR_small (DICOM)", "dicom_single/MR_small.dcm"),
    ("emri_small (DICOM)", "dicom_single/emri_small.dcm"),
    ("DTI FA", "dti_brain/FA.nii.gz"),
    ("nucleon", "sim_classic/nucleon.nrrd"),
    ("neghip", "sim_classic/neghip.slc"),
    ("iron protein", "sim_classic/ironProt.vtk"),
    ("bucky", "sim_classic/Bucky.nhdr"),
]
WIDTH, HEIGHT, COLUMNS = 180, 200, 6  # per tile: the Vive's 0.9 aspect


def read_png(path):
    data = open(path, "rb").read()
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", chunk[:10])
        elif kind == b"IDAT":
            idat += chunk
    assert depth == 8 and colour in (2, 6), path
    ch = 3 if colour == 2 else 4
    raw, stride, rows, prev, q = zlib.decompress(idat), w * ch, [], bytearray(w * ch), 0
    for _ in range(h):
        f, line = raw[q], bytearray(raw[q + 1:q + 1 + stride])
        q += 1 + stride
        for x in range(stride):
            a = line[x - ch] if x >= ch else 0
            b, c = prev[x], prev[x - ch] if x >= ch else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line[i] for i in range(stride) if i % ch < 3))
        prev = line
    return w, h, rows


def write_png(path, w, h, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    raw = b"".join(b"\x00" + r for r in rows)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    bin_dir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
    out_dir = sys.argv[2] if len(sys.argv) > 2 else "docs/first-look"
    data = "../shared/data"
    os.makedirs(out_dir, exist_ok=True)
    tiles, table = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, rel) in enumerate(DATASETS):
            path = os.path.join(data, rel)
            if not os.path.exists(path):
                print(f"[{i + 1}/{len(DATASETS)}] {label}: {path} missing, skipped", file=sys.stderr)
                continue
            print(f"[{i + 1}/{len(DATASETS)}] {label}", file=sys.stderr, flush=True)
            out = os.path.join(tmp, str(i))
            cmd = [os.path.join(bin_dir, "stereocast-render"), path, "--width", str(WIDTH), "--height",
                   str(HEIGHT), "--quiet", "--out", out]
            run = subprocess.run(cmd, capture_output=True, text=True,
                                 env=dict(os.environ, LP_NUM_THREADS=os.environ.get("LP_NUM_THREADS", "2")))
            if run.returncode != 0:
                print(f"  failed ({run.returncode}): {run.stderr.strip()}", file=sys.stderr)
                continue
            s = json.load(open(os.path.join(out, "summary.json")))
            tiles.append(read_png(os.path.join(out, "left.png")))
            look, w = s["first_look"], s["display_window"]
            window = f"{w[0]:g} / {w[1]:g}" if w else "whole range"
            table.append(f"| {len(tiles)} | {label} | {look['modality']} ({look['modality_reason']}) | "
                         f"{s['transfer_function']} | {window} | {s['shading']} | {s['framing']['mode']} |")
    rows_of_tiles = (len(tiles) + COLUMNS - 1) // COLUMNS
    sheet = []
    for r in range(rows_of_tiles):
        for y in range(HEIGHT):
            line = b""
            for c in range(COLUMNS):
                k = r * COLUMNS + c
                line += tiles[k][2][y] if k < len(tiles) else bytes(3 * WIDTH)
            sheet.append(line)
    write_png(os.path.join(out_dir, "contact-sheet.png"), COLUMNS * WIDTH, len(sheet), sheet)
    md = ["| # | dataset | modality (why) | transfer function | window (level / width) | shading | framing |",
          "|---|---|---|---|---|---|---|"] + table
    open(os.path.join(out_dir, "first-look.md"), "w").write(
        "Tiles left to right, top to bottom (left eye, " + f"{WIDTH}x{HEIGHT}, Vive profile, no options).\n\n" +
        "\n".join(md) + "\n")
    print(f"wrote {out_dir}/contact-sheet.png ({len(tiles)} datasets) and {out_dir}/first-look.md", file=sys.stderr)


if __name__ == "__main__":
    main()
