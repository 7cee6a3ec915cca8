"""Explored volume vs time per strategy (mean over seeds), one PNG per (world, agents), with gnuplot."""

import os
import subprocess

from aggregate import mean_timeline

COLOURS = {"mui-tare": "#d62728", "mtare": "#1f77b4", "trust": "#2ca02c", "smmr": "#9467bd"}


def _quote(path):
    return "'" + path.replace("'", "''") + "'"


def plot_cell_group(cells, world, agents, strategies, img_dir, tmp_dir):
    """Writes img_dir/<world>-n<agents>.png; returns (path, problem) with one of them None."""
    series = []
    for s in strategies:
        c = cells.get((world, agents, s))
        if c is None:
            continue
        t = mean_timeline(c.with_summary)
        if t:
            series.append((s, t))
    if not series:
        return None, f"{world} N={agents}: no timeline to plot"
    os.makedirs(img_dir, exist_ok=True)
    os.makedirs(tmp_dir, exist_ok=True)
    plots = []
    for s, t in series:
        data = os.path.join(tmp_dir, f"{world}-n{agents}-{s}.dat")
        with open(data, "w", encoding="utf-8") as f:
            for ts, v, n in t:
                f.write(f"{ts:g} {v / 1000.0:.3f} {n}\n")
        n = max(x[2] for x in t)
        plots.append(f"{_quote(data)} using 1:2 with lines lw 2 lc rgb '{COLOURS.get(s, '#000000')}' "
                     f"title '{s} (mean of {n})'")
    png = os.path.join(img_dir, f"{world}-n{agents}.png")
    script = "\n".join([
        "set terminal pngcairo size 900,540 noenhanced",
        f"set output {_quote(png)}",
        f"set title '{world}, {agents} agent{'s' if agents > 1 else ''}: explored volume vs time (mean over seeds)'",
        "set xlabel 'simulated time (s)'",
        "set ylabel 'explored volume (1000 m3)'",
        "set key left top",
        "set grid",
        "plot " + ", ".join(plots),
        "",
    ])
    try:
        p = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, f"gnuplot: {e}"
    if p.returncode != 0:
        return None, f"gnuplot failed for {png}: {p.stderr.strip()}"
    return png, None
