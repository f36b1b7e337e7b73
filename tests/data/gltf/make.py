#!/usr/bin/env python3
"""Writes the small glTF files the fuzz target starts from (and tests may read): a textured,
indexed quad as .glb (binary chunk, embedded PNG) and a strip as .gltf with a data-URI buffer."""
import base64, json, struct, zlib

def png(width, height, rgba):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\0" + bytes(rgba[y * width * 4:(y + 1) * width * 4]) for y in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))

def pad(b, fill=b"\0"):
    return b + fill * (-len(b) % 4)

positions = struct.pack("<12f", 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0.01, 0.01, 0)
normals = struct.pack("<12f", *([0, 0, 1] * 4))
uvs = struct.pack("<8f", 0, 0, 1, 0, 0, 1, 1, 1)
indices = struct.pack("<6H", 0, 1, 2, 1, 3, 2)
image = png(2, 2, [255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128])
parts = [positions, normals, uvs, pad(indices), pad(image)]
offsets, binary = [], b""
for p in parts:
    offsets.append(len(binary))
    binary += p
views = [{"buffer": 0, "byteOffset": offsets[i], "byteLength": len(parts[i])} for i in range(5)]
views[3]["byteLength"] = len(indices)
views[4]["byteLength"] = len(image)
doc = {
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "translation": [0.001, 0, 0]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3,
                                "material": 0}]}],
    "materials": [{"name": "quad", "alphaMode": "MASK", "alphaCutoff": 0.4,
                   "pbrMetallicRoughness": {"baseColorFactor": [1, 0.9, 0.8, 1], "baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0}], "images": [{"bufferView": 4, "mimeType": "image/png"}],
    "buffers": [{"byteLength": len(binary)}], "bufferViews": views,
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [0.01, 0.01, 0]},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}],
}
text = pad(json.dumps(doc).encode(), b" ")
glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + 8 + len(binary))
glb += struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(binary), b"BIN\0") + binary
open("quad.glb", "wb").write(glb)

strip = dict(doc)
strip["meshes"] = [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 5}]}]
for k in ("materials", "textures", "images"):
    strip.pop(k)
strip["bufferViews"] = views[:1]
strip["accessors"] = doc["accessors"][:1]
strip["buffers"] = [{"byteLength": len(positions),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(positions).decode()}]
open("strip.gltf", "w").write(json.dumps(strip))
