#!/usr/bin/env python3
"""Writes the S3 textures as PNG (standard library only): the floor checker and the pane.

They are the texels of fixel::scenes::s3 (CHECKER_TEXELS before Rgb565 conversion, and
PANE_TEXELS); cli/tests/cli.rs checks that the scene files reading them render S3 exactly.
Run from this directory: python3 make.py
"""
import struct
import zlib


def png(path, width, height, rows, channels):
    color_type = {3: 2, 4: 6}[channels]
    raw = b"".join(b"\x00" + bytes(r) for r in rows)

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


# Floor: 64x64, squares of 8x8 texels, light where (x/8 + y/8) is even.
LIGHT, DARK = (230, 230, 230), (90, 90, 100)
rows = []
for y in range(64):
    row = []
    for x in range(64):
        row += LIGHT if (x // 8 + y // 8) % 2 == 0 else DARK
    rows.append(row)
png("checker.png", 64, 64, rows, 3)

# Pane: 32x32 RGBA, (140, 200, 255) with alpha 128, and a 4-texel border of alpha 0.
rows = []
for y in range(32):
    row = []
    for x in range(32):
        border = x < 4 or y < 4 or x >= 28 or y >= 28
        row += (140, 200, 255, 0 if border else 128)
    rows.append(row)
png("pane.png", 32, 32, rows, 4)
