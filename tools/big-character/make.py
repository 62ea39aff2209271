#!/usr/bin/env python3
"""Writes a large skinned test character for import timing (issue 16): a tube of
RINGS x SEGMENTS vertices (2 * (RINGS - 1) * SEGMENTS triangles) skinned to a chain of
JOINTS joints along +Y, each vertex weighted to the two joints nearest its height, with one
LINEAR clip bending every joint. Defaults: 2501 rings x 200 segments = 500,200 vertices,
1,000,000 triangles, 200 joints. Deterministic (no randomness); standard library only.

usage: make.py OUT.glb [--rings N] [--segments N] [--joints N]
"""
import argparse
import json
import math
import struct


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--rings", type=int, default=2501)
    ap.add_argument("--segments", type=int, default=200)
    ap.add_argument("--joints", type=int, default=200)
    a = ap.parse_args()
    rings, segs, joints = a.rings, a.segments, a.joints
    height = 2.0
    bone = height / joints

    pos = bytearray()
    nrm = bytearray()
    jnt = bytearray()
    wgt = bytearray()
    for r in range(rings):
        y = height * r / (rings - 1)
        # The two joints around this height and the blend between them.
        f = min(y / bone, joints - 1.0)
        j0 = min(int(f), joints - 1)
        j1 = min(j0 + 1, joints - 1)
        t = f - j0 if j1 != j0 else 0.0
        for s in range(segs):
            ang = 2.0 * math.pi * s / segs
            c, sn = math.cos(ang), math.sin(ang)
            pos += struct.pack("<3f", 0.1 * c, y, 0.1 * sn)
            nrm += struct.pack("<3f", c, 0.0, sn)
            jnt += struct.pack("<4H", j0, j1, 0, 0)
            wgt += struct.pack("<4f", 1.0 - t, t, 0.0, 0.0)
    idx = bytearray()
    for r in range(rings - 1):
        for s in range(segs):
            a0 = r * segs + s
            a1 = r * segs + (s + 1) % segs
            b0 = a0 + segs
            b1 = a1 + segs
            idx += struct.pack("<6I", a0, b0, a1, a1, b0, b1)
    ibm = bytearray()
    for j in range(joints):
        ibm += struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -j * bone, 0, 1)
    times = struct.pack("<3f", 0.0, 1.0, 2.0)
    half = math.sin(math.radians(1.0) / 2.0), math.cos(math.radians(1.0) / 2.0)
    rot = struct.pack("<12f", 0, 0, 0, 1, half[0], 0, 0, half[1], 0, 0, 0, 1)

    bin_ = bytearray()
    views = []

    def view(data):
        while len(bin_) % 4:
            bin_.append(0)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data)})
        bin_.extend(data)
        return len(views) - 1

    nv = rings * segs
    accessors = [
        {"bufferView": view(pos), "componentType": 5126, "count": nv, "type": "VEC3",
         "min": [-0.1, 0.0, -0.1], "max": [0.1, height, 0.1]},
        {"bufferView": view(nrm), "componentType": 5126, "count": nv, "type": "VEC3"},
        {"bufferView": view(jnt), "componentType": 5123, "count": nv, "type": "VEC4"},
        {"bufferView": view(wgt), "componentType": 5126, "count": nv, "type": "VEC4"},
        {"bufferView": view(idx), "componentType": 5125, "count": len(idx) // 4, "type": "SCALAR"},
        {"bufferView": view(ibm), "componentType": 5126, "count": joints, "type": "MAT4"},
        {"bufferView": view(times), "componentType": 5126, "count": 3, "type": "SCALAR",
         "min": [0.0], "max": [2.0]},
        {"bufferView": view(rot), "componentType": 5126, "count": 3, "type": "VEC4"},
    ]
    nodes = [{"name": f"joint{j}", "translation": [0.0, 0.0 if j == 0 else bone, 0.0]}
             for j in range(joints)]
    for j in range(joints - 1):
        nodes[j]["children"] = [j + 1]
    nodes.append({"name": "body", "mesh": 0, "skin": 0})
    doc = {
        "asset": {"version": "2.0", "generator": "puppetry tools/big-character/make.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, joints]}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2,
                                                   "WEIGHTS_0": 3}, "indices": 4}]}],
        "skins": [{"joints": list(range(joints)), "inverseBindMatrices": 5, "skeleton": 0}],
        "animations": [{"name": "bend",
                        "channels": [{"sampler": 0, "target": {"node": j, "path": "rotation"}}
                                     for j in range(joints)],
                        "samplers": [{"input": 6, "output": 7}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(bin_)}],
    }
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    bin_ += b"\0" * (-len(bin_) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    with open(a.out, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<I4s", len(js), b"JSON"))
        f.write(js)
        f.write(struct.pack("<I4s", len(bin_), b"BIN\0"))
        f.write(bin_)
    print(f"{a.out}: {nv} vertices, {len(idx) // 12} triangles, {joints} joints, {total} bytes")


if __name__ == "__main__":
    main()
