"""A minimal PNG writer (RGB, 8 bit) with numpy and zlib, for galleries on machines without imaging libraries."""
import struct
import zlib

import numpy as np


def write_png(path, rgb):
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[r].tobytes() for r in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


# unknown, free, occupied (the paper's figures: violet, blue, yellow)
PALETTE = np.array([[68, 1, 84], [59, 130, 200], [253, 231, 37]], dtype=np.uint8)


def grid_to_rgb(cells):
    """int8 grid (H, W) in the core/grid.h raster -> RGB image with +y (row) pointing up."""
    img = PALETTE[np.clip(np.asarray(cells, dtype=np.int64) + 1, 0, 2)]
    return img[::-1]  # row 0 (most negative y) at the bottom


def mark(img, point_m, color, grid=240, resolution=0.1, size=4):
    """Draws a cross at a robot-frame point (metres) on an image made by grid_to_rgb."""
    col = int(np.floor(point_m[0] / resolution + grid / 2))
    row = int(np.floor(point_m[1] / resolution + grid / 2))
    y = grid - 1 - row
    for d in range(-size, size + 1):
        for yy, xx in ((y + d, col + d), (y + d, col - d)):
            if 0 <= yy < img.shape[0] and 0 <= xx < img.shape[1]:
                img[yy, xx] = color
    return img
