"""Plots the learning curves train.py writes to RUN/curves.csv, as one PNG.

  /usr/bin/python3 -m pace_models.plot_curves RUN [RUN2 ...] [--out PNG]

One panel per metric (validation forecast-region free and occupied IoU, G2 error median and share within
1 m for both decodings, training and validation loss) against the training step; one line per run, so
runs trained with different --subgoal-loss settings compare directly (their losses are not on one scale:
compare the IoU and G2 panels). Default output: RUN/curves.png for the first RUN.

Drawn with numpy and png.py (a 5 x 7 pixel font, no imaging library), so it runs with Debian's python3
and nothing else installed.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np

from . import png

PANELS = (("val_free_iou_forecast", "FORECAST IOU FREE"),
          ("val_occupied_iou_forecast", "FORECAST IOU OCCUPIED"),
          ("val_subgoal_err_median_m", "G2 MEDIAN ERROR (M), ARGMAX"),
          ("val_subgoal_within_1m", "G2 WITHIN 1 M, ARGMAX"),
          ("val_subgoal_err_median_m_soft", "G2 MEDIAN ERROR (M), SOFT-ARGMAX"),
          ("val_subgoal_within_1m_soft", "G2 WITHIN 1 M, SOFT-ARGMAX"),
          ("train_loss", "TRAINING LOSS (RUNNING MEAN)"),
          ("val_loss", "VALIDATION LOSS"))
COLOURS = ((31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189), (255, 127, 14), (23, 190, 207),
           (140, 86, 75), (227, 119, 194))
PANEL_W, PANEL_H = 420, 250
MARGIN_L, MARGIN_R, MARGIN_T, MARGIN_B = 62, 14, 24, 30

# 5 x 7 glyphs, one string of 7 rows of 5 pixels each ('#' set).
_FONT = {
    " ": ".....|.....|.....|.....|.....|.....|.....",
    "0": ".###.|#...#|#..##|#.#.#|##..#|#...#|.###.", "1": "..#..|.##..|..#..|..#..|..#..|..#..|.###.",
    "2": ".###.|#...#|....#|...#.|..#..|.#...|#####", "3": "####.|....#|....#|.###.|....#|....#|####.",
    "4": "...#.|..##.|.#.#.|#..#.|#####|...#.|...#.", "5": "#####|#....|####.|....#|....#|#...#|.###.",
    "6": ".###.|#....|#....|####.|#...#|#...#|.###.", "7": "#####|....#|...#.|..#..|.#...|.#...|.#...",
    "8": ".###.|#...#|#...#|.###.|#...#|#...#|.###.", "9": ".###.|#...#|#...#|.####|....#|....#|.###.",
    "A": ".###.|#...#|#...#|#####|#...#|#...#|#...#", "B": "####.|#...#|#...#|####.|#...#|#...#|####.",
    "C": ".###.|#...#|#....|#....|#....|#...#|.###.", "D": "####.|#...#|#...#|#...#|#...#|#...#|####.",
    "E": "#####|#....|#....|####.|#....|#....|#####", "F": "#####|#....|#....|####.|#....|#....|#....",
    "G": ".###.|#...#|#....|#.###|#...#|#...#|.####", "H": "#...#|#...#|#...#|#####|#...#|#...#|#...#",
    "I": ".###.|..#..|..#..|..#..|..#..|..#..|.###.", "J": "..###|...#.|...#.|...#.|...#.|#..#.|.##..",
    "K": "#...#|#..#.|#.#..|##...|#.#..|#..#.|#...#", "L": "#....|#....|#....|#....|#....|#....|#####",
    "M": "#...#|##.##|#.#.#|#.#.#|#...#|#...#|#...#", "N": "#...#|#...#|##..#|#.#.#|#..##|#...#|#...#",
    "O": ".###.|#...#|#...#|#...#|#...#|#...#|.###.", "P": "####.|#...#|#...#|####.|#....|#....|#....",
    "Q": ".###.|#...#|#...#|#...#|#.#.#|#..#.|.##.#", "R": "####.|#...#|#...#|####.|#.#..|#..#.|#...#",
    "S": ".####|#....|#....|.###.|....#|....#|####.", "T": "#####|..#..|..#..|..#..|..#..|..#..|..#..",
    "U": "#...#|#...#|#...#|#...#|#...#|#...#|.###.", "V": "#...#|#...#|#...#|#...#|#...#|.#.#.|..#..",
    "W": "#...#|#...#|#...#|#.#.#|#.#.#|#.#.#|.#.#.", "X": "#...#|#...#|.#.#.|..#..|.#.#.|#...#|#...#",
    "Y": "#...#|#...#|.#.#.|..#..|..#..|..#..|..#..", "Z": "#####|....#|...#.|..#..|.#...|#....|#####",
    ".": ".....|.....|.....|.....|.....|.##..|.##..", ",": ".....|.....|.....|.....|.##..|..#..|.#...",
    "-": ".....|.....|.....|.###.|.....|.....|.....", "_": ".....|.....|.....|.....|.....|.....|#####",
    "/": "....#|....#|...#.|..#..|.#...|#....|#....", ":": ".....|.##..|.##..|.....|.##..|.##..|.....",
    "(": "...#.|..#..|.#...|.#...|.#...|..#..|...#.", ")": ".#...|..#..|...#.|...#.|...#.|..#..|.#...",
    "+": ".....|..#..|..#..|#####|..#..|..#..|.....", "=": ".....|.....|#####|.....|#####|.....|.....",
    "%": "##..#|##..#|...#.|..#..|.#...|#..##|#..##", "?": ".###.|#...#|....#|...#.|..#..|.....|..#..",
}
_GLYPHS = {k: np.array([[c == "#" for c in row] for row in v.split("|")], dtype=bool) for k, v in _FONT.items()}


def text_width(s):
    return 6 * len(s) - 1 if s else 0


def draw_text(img, x, y, s, colour=(0, 0, 0)):
    """Draws s (upper-cased; unknown characters as '?') with its top-left corner at pixel (x, y)."""
    for i, ch in enumerate(s.upper()):
        g = _GLYPHS.get(ch, _GLYPHS["?"])
        x0 = x + 6 * i
        ys, xs = np.nonzero(g)
        ys, xs = ys + y, xs + x0
        ok = (ys >= 0) & (ys < img.shape[0]) & (xs >= 0) & (xs < img.shape[1])
        img[ys[ok], xs[ok]] = colour


def draw_line(img, x0, y0, x1, y1, colour, width=2):
    """A line between two pixel positions (floats), `width` pixels thick."""
    n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
    xs = np.rint(np.linspace(x0, x1, n + 1)).astype(int)
    ys = np.rint(np.linspace(y0, y1, n + 1)).astype(int)
    for dx in range(width):
        for dy in range(width):
            xx, yy = xs + dx - width // 2, ys + dy - width // 2
            ok = (yy >= 0) & (yy < img.shape[0]) & (xx >= 0) & (xx < img.shape[1])
            img[yy[ok], xx[ok]] = colour


def nice_ticks(lo, hi, count=4):
    """About `count` round tick values covering [lo, hi]."""
    if hi <= lo:
        hi = lo + 1.0
    raw = (hi - lo) / count
    mag = 10 ** math.floor(math.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=10 * mag)
    first = math.floor(lo / step) * step
    last = math.ceil(hi / step) * step
    return [first + k * step for k in range(int(round((last - first) / step)) + 1)]


def fmt(v, step):
    """A tick label with as many decimals as the tick step needs."""
    if abs(v) < step * 1e-6:
        return "0"
    d = max(0, -math.floor(math.log10(step) + 1e-9))
    while d < 6 and abs(step * 10 ** d - round(step * 10 ** d)) > 1e-6:
        d += 1
    return f"{v:.{d}f}"


def draw_panel(img, ox, oy, title, series):
    """One panel with its top-left corner at (ox, oy); series: [(steps, values, colour)]."""
    img[oy:oy + PANEL_H, ox:ox + PANEL_W] = 255
    draw_text(img, ox + MARGIN_L, oy + 8, title)
    px0, px1 = ox + MARGIN_L, ox + PANEL_W - MARGIN_R
    py0, py1 = oy + MARGIN_T, oy + PANEL_H - MARGIN_B
    pts = [(np.asarray(s, float), np.asarray(v, float), c) for s, v, c in series]
    pts = [(s[np.isfinite(v)], v[np.isfinite(v)], c) for s, v, c in pts]
    pts = [p for p in pts if len(p[0])]
    if not pts:
        draw_text(img, px0 + 10, (py0 + py1) // 2, "NO DATA", (120, 120, 120))
        return
    all_s = np.concatenate([p[0] for p in pts])
    all_v = np.concatenate([p[1] for p in pts])
    xt = nice_ticks(0.0 if all_s.min() >= 0 else all_s.min(), max(all_s.max(), 1.0))
    lo, hi = float(all_v.min()), float(all_v.max())
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi) * 0.05, 0.01)
    yt = nice_ticks(lo - pad, hi + pad)
    xmin, xmax, ymin, ymax = xt[0], xt[-1], yt[0], yt[-1]

    def to_px(s, v):
        return (px0 + (s - xmin) / (xmax - xmin) * (px1 - px0), py1 - (v - ymin) / (ymax - ymin) * (py1 - py0))

    for t in yt:
        _, y = to_px(xmin, t)
        img[int(round(y)), px0:px1] = (225, 225, 225)
        label = fmt(t, yt[1] - yt[0])
        draw_text(img, px0 - 6 - text_width(label), int(round(y)) - 3, label)
    for t in xt:
        x, _ = to_px(t, ymin)
        img[py0:py1, int(round(x))] = (225, 225, 225)
        label = fmt(t, xt[1] - xt[0])
        draw_text(img, int(round(x)) - text_width(label) // 2, py1 + 6, label)
    img[py0:py1 + 1, px0] = 0
    img[py1, px0:px1 + 1] = 0
    for s, v, c in pts:
        xy = [to_px(a, b) for a, b in zip(s, v)]
        for (xa, ya), (xb, yb) in zip(xy[:-1], xy[1:]):
            draw_line(img, xa, ya, xb, yb, c)
        for x, y in xy:  # a dot per evaluation
            xi, yi = int(round(x)), int(round(y))
            img[max(yi - 2, 0):yi + 3, max(xi - 2, 0):xi + 3] = c


def read_curves(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))

    def num(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return math.nan

    cols = {k: [num(r.get(k)) for r in rows] for k in (rows[0].keys() if rows else [])}
    return cols


def render(runs, out):
    """runs: [(name, columns dict)]; writes the PNG and returns its (height, width)."""
    cols_n = 2
    rows_n = math.ceil(len(PANELS) / cols_n)
    legend_h = 16 * len(runs) + 14
    w, h = cols_n * PANEL_W, rows_n * PANEL_H + legend_h + 6
    img = np.full((h, w, 3), 255, dtype=np.uint8)
    for i, (key, title) in enumerate(PANELS):
        ox, oy = (i % cols_n) * PANEL_W, legend_h + (i // cols_n) * PANEL_H
        series = [(c.get("step", []), c.get(key, [math.nan] * len(c.get("step", []))), COLOURS[j % len(COLOURS)])
                  for j, (_, c) in enumerate(runs)]
        draw_panel(img, ox, oy, title, series)
    for j, (name, _) in enumerate(runs):
        y = 6 + 16 * j
        img[y + 1:y + 6, 12:32] = COLOURS[j % len(COLOURS)]
        draw_text(img, 40, y, name)
    draw_text(img, w - 6 - text_width("X: TRAINING STEP"), 6, "X: TRAINING STEP", (90, 90, 90))
    png.write_png(out, img)
    return img.shape[:2]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run directories (each with curves.csv)")
    ap.add_argument("--out", default=None, help="PNG to write (default: RUN/curves.png of the first run)")
    args = ap.parse_args(argv)
    runs = []
    for r in args.runs:
        path = os.path.join(r, "curves.csv")
        if not os.path.exists(path):
            sys.exit(f"{path}: not found (train.py writes it when --eval-every > 0)")
        runs.append((os.path.basename(os.path.normpath(r)), read_curves(path)))
    out = args.out or os.path.join(args.runs[0], "curves.png")
    h, w = render(runs, out)
    print(f"wrote {out} ({w} x {h}, {len(runs)} run(s), {sum(len(c.get('step', [])) for _, c in runs)} points)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
