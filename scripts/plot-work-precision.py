#!/usr/bin/env python3
"""The error-versus-work figure of docs/performance.md from the CSV of the sim-core example
`work_precision` (standard library only; writes a plain SVG):

    cargo run --release -p sim-core --example work_precision > target/work_precision.csv
    scripts/plot-work-precision.py target/work_precision.csv docs/figures/work_precision.svg

One panel: each preset's largest sampled-trajectory error against a DOPRI5 run at rtol 1e-13,
against its right-hand-side evaluations; a line through its DOPRI5 runs (rtol 1e-6 … 1e-11,
atol = rtol / 100), a dashed one through its runs of DOPRI5 switching to RODAS4 (rtol 1e-7 …
1e-11), crosses for RK4 (dt 1e-4, 5e-5, 2.5e-5), a ring on the preset's default.
"""
import csv
import math
import sys

COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
W, H = 760, 500
LEFT, RIGHT, TOP, BOTTOM = 80, 230, 30, 60
X_DECADES = (3.5, 6.5)  # log10 of evaluations
Y_DECADES = (-15.0, -7.0)  # log10 of the error


def read(path):
    rows = []
    with open(path, newline="") as f:
        lines = []
        for line in f:
            if not line.strip():
                break  # the study is the first table
            lines.append(line)
    for r in csv.DictReader(lines):
        rows.append(r)
    return rows


def px(evals):
    lo, hi = X_DECADES
    return LEFT + (math.log10(evals) - lo) / (hi - lo) * (W - LEFT - RIGHT)


def py(err):
    lo, hi = Y_DECADES
    e = min(max(err, 10**lo), 10**hi)
    return TOP + (hi - math.log10(e)) / (hi - lo) * (H - TOP - BOTTOM)


def main():
    rows = read(sys.argv[1])
    presets = list(dict.fromkeys(r["preset"] for r in rows))
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>']
    x0, x1, y0, y1 = LEFT, W - RIGHT, TOP, H - BOTTOM
    for d in range(int(X_DECADES[0]) + 1, int(X_DECADES[1]) + 1):
        x = px(10**d)
        out.append(f'<line x1="{x:.1f}" y1="{y0}" x2="{x:.1f}" y2="{y1}" stroke="#ddd"/>')
        out.append(f'<text x="{x:.1f}" y="{y1 + 18}" text-anchor="middle">10^{d}</text>')
    for d in range(int(Y_DECADES[0]), int(Y_DECADES[1]) + 1):
        y = py(10**d)
        out.append(f'<line x1="{x0}" y1="{y:.1f}" x2="{x1}" y2="{y:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{x0 - 8}" y="{y + 4:.1f}" text-anchor="end">1e{d}</text>')
    out.append(f'<rect x="{x0}" y="{y0}" width="{x1 - x0}" height="{y1 - y0}" fill="none" stroke="black"/>')
    out.append(f'<text x="{(x0 + x1) / 2}" y="{H - 15}" text-anchor="middle">right-hand-side evaluations</text>')
    out.append(f'<text x="18" y="{(y0 + y1) / 2}" text-anchor="middle" '
               f'transform="rotate(-90 18 {(y0 + y1) / 2})">largest sample error against rtol 1e-13 (rad, m)</text>')
    for i, name in enumerate(presets):
        c = COLOURS[i % len(COLOURS)]
        mine = [r for r in rows if r["preset"] == name]
        pts = [(int(r["evaluations"]), float(r["max_sample_error"])) for r in mine if r["method"] == "dopri5"]
        path = " ".join(f"{px(e):.1f},{py(v):.1f}" for e, v in pts)
        out.append(f'<polyline points="{path}" fill="none" stroke="{c}" stroke-width="1.5"/>')
        for e, v in pts:
            out.append(f'<circle cx="{px(e):.1f}" cy="{py(v):.1f}" r="2.5" fill="{c}"/>')
        sw = [(int(r["evaluations"]), float(r["max_sample_error"])) for r in mine if r["method"] == "dopri5_rodas4"]
        path = " ".join(f"{px(e):.1f},{py(v):.1f}" for e, v in sw)
        out.append(f'<polyline points="{path}" fill="none" stroke="{c}" stroke-width="1.5" stroke-dasharray="5,3"/>')
        for e, v in sw:
            out.append(f'<rect x="{px(e) - 2.5:.1f}" y="{py(v) - 2.5:.1f}" width="5" height="5" fill="{c}"/>')
        for r in mine:
            e, v = int(r["evaluations"]), float(r["max_sample_error"])
            if r["method"] == "rk4":
                x, y = px(e), py(v)
                out.append(f'<path d="M{x - 4:.1f},{y - 4:.1f}L{x + 4:.1f},{y + 4:.1f}'
                           f'M{x - 4:.1f},{y + 4:.1f}L{x + 4:.1f},{y - 4:.1f}" stroke="{c}"/>')
            elif r["method"] == "default":
                out.append(f'<circle cx="{px(e):.1f}" cy="{py(v):.1f}" r="6" fill="none" stroke="{c}" stroke-width="1.5"/>')
        ly = y0 + 16 + 18 * i
        out.append(f'<line x1="{x1 + 15}" y1="{ly - 4}" x2="{x1 + 35}" y2="{ly - 4}" stroke="{c}" stroke-width="2"/>')
        out.append(f'<text x="{x1 + 40}" y="{ly}">{name}</text>')
    ly = y0 + 16 + 18 * (len(presets) + 1)
    for k, text in enumerate(["line: DOPRI5, rtol 1e-6 … 1e-11", "dashed: DOPRI5 → RODAS4,",
                              "    rtol 1e-7 … 1e-11", "ring: the preset's default",
                              "cross: RK4, dt 1e-4 … 2.5e-5"]):
        out.append(f'<text x="{x1 + 15}" y="{ly + 16 * k}">{text}</text>')
    out.append("</svg>")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
