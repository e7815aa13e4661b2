#!/usr/bin/env python3
"""Convert a Newell teaset index file (or a .bpt file) into a raw binary buffer of bicubic
Bezier control points for the native scene format's {"buffer": ...} arrays.

Output: 16 * patch_count little-endian f32 triples (x, y, z), u varying fastest, in file order,
with no header. Prints the point count to use as the buffer reference's "count".

Usage: tools/patches_to_bin.py ../shared/assets/patches/newell_teaset/teacup scenes/teacup.bin
"""

import struct
import sys


def nonblank(path):
    with open(path, encoding="utf-8") as f:
        return [line.strip() for line in f if line.strip()]


def tokens(line):
    return [t for t in line.replace(",", " ").split() if t]


def read_teaset(path):
    lines = nonblank(path)
    n = int(lines[0])
    patches = [[int(t) for t in tokens(lines[1 + i])] for i in range(n)]
    nv = int(lines[1 + n])
    verts = [tuple(float(t) for t in tokens(lines[2 + n + i])) for i in range(nv)]
    if len(lines) != 2 + n + nv or any(len(p) != 16 for p in patches):
        sys.exit(f"{path}: not a well-formed teaset file")
    return [verts[i - 1] for p in patches for i in p]


def read_bpt(path):
    lines = nonblank(path)
    n = int(lines[0])
    points = []
    for k in range(n):
        if tokens(lines[1 + 17 * k]) != ["3", "3"]:
            sys.exit(f"{path}: patch {k + 1} is not bicubic")
        points += [tuple(float(t) for t in tokens(lines[2 + 17 * k + j])) for j in range(16)]
    return points


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, dst = sys.argv[1], sys.argv[2]
    points = read_bpt(src) if src.endswith(".bpt") else read_teaset(src)
    with open(dst, "wb") as f:
        for p in points:
            f.write(struct.pack("<3f", *p))
    print(f"{dst}: {len(points)} points ({len(points) // 16} patches), {12 * len(points)} bytes")


if __name__ == "__main__":
    main()
