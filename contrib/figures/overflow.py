"""Text or marks that run off a figure: every SVG under a directory is rendered by rsvg
(`rsvg-convert`, Debian: librsvg2-bin) on a canvas 400 px wider and taller than its own, and any
ink outside the figure's own width and height is reported. Plotters writes text without measuring
it (src/analysis/text.rs estimates widths), so this is the check that the estimate holds for the
font `sans-serif` resolves to here.

    .venv/bin/python contrib/figures/overflow.py report

Exit status 1 when a figure has ink outside. Needs numpy and imageio (the project's .venv).
"""
import os
import re
import subprocess
import sys
import tempfile

import imageio.v3 as iio
import numpy as np

MARGIN = 400


def ink_outside(path):
    """(px past the right edge, px past the bottom) of `path`'s ink."""
    svg = open(path).read()
    m = re.match(r'<svg width="(\d+)" height="(\d+)" viewBox="0 0 (\d+) (\d+)"', svg)
    if not m:
        sys.exit(f"{path}: no <svg width height viewBox> header")
    w, h = int(m.group(1)), int(m.group(2))
    wide = svg.replace(m.group(0), f'<svg width="{w + MARGIN}" height="{h + MARGIN}" viewBox="0 0 {w + MARGIN} {h + MARGIN}"', 1)
    with tempfile.TemporaryDirectory() as d:
        open(f"{d}/wide.svg", "w").write(wide)
        subprocess.run(["rsvg-convert", f"{d}/wide.svg", "-b", "white", "-o", f"{d}/wide.png"], check=True)
        ink = (iio.imread(f"{d}/wide.png")[..., :3] < 200).any(-1)
    cols, rows = np.nonzero(ink[:, w:].any(0))[0], np.nonzero(ink[h:, :].any(1))[0]
    return (int(cols.max()) + 1 if len(cols) else 0), (int(rows.max()) + 1 if len(rows) else 0)


def main(root):
    bad = 0
    for d, _, files in sorted(os.walk(root)):
        for f in sorted(files):
            if f.endswith(".svg"):
                right, bottom = ink_outside(os.path.join(d, f))
                if right or bottom:
                    bad += 1
                    print(f"{os.path.join(d, f)}: ink {right} px past the right edge, {bottom} px past the bottom")
    print(f"{bad} figure(s) with ink outside")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
