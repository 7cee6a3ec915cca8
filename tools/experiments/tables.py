"""Markdown tables of an aggregated matrix, in the layout of the paper's Tables I and II, plus one
table with every cell and figure. Pure: cells in, text out."""

NAMES = {"mui-tare": "ours (mui-tare)", "mtare": "mTARE", "trust": "TRUST-Explorer", "smmr": "SMMR-Explorer"}


def fmt(stat, digits=1, unit=""):
    """'mean ± sd (n)' or 'n/a'; n is shown when not every run contributed."""
    m, sd, n = stat
    if m is None:
        return "n/a"
    return f"{m:.{digits}f} ± {sd:.{digits}f}{unit}"


def fmt_n(stat, total, digits=1):
    m, sd, n = stat
    if m is None:
        return f"n/a (0/{total})"
    text = f"{m:.{digits}f} ± {sd:.{digits}f}"
    return text if n == total else f"{text} ({n}/{total})"


def _row(cells):
    return "| " + " | ".join(cells) + " |"


def paper_table(cells, world_list, baseline, metrics, title):
    """A table like the paper's: metric rows, columns baseline N=2, N=3, ours N=2, N=3 (one block per world)."""
    lines = [f"**{title}**", ""]
    head = ["env", "metric"] + [f"{NAMES[s]} N={n}" for s in (baseline, "mui-tare") for n in (2, 3)]
    lines += [_row(head), _row(["---"] * len(head))]
    for w in world_list:
        for label, key, digits in metrics:
            row = [w, label]
            for s in (baseline, "mui-tare"):
                for n in (2, 3):
                    c = cells.get((w, n, s))
                    row.append("-" if c is None else fmt_n(c.stat(key), len(c.results), digits))
            lines.append(_row(row))
    return "\n".join(lines) + "\n"


def table_one(cells, worlds, level_pct):
    return paper_table(cells, worlds, "trust", [
        ("Exploration time (s)", "exploration_time_s", 1),
        (f"Time to {level_pct:g} % of the explorable volume (s)", "time_to_level_s", 1),
        ("Explored at the end (% of explorable)", "explored_pct", 1),
        ("Merges", "merges", 1),
        ("Wrong merges", "wrong_merges", 1),
    ], "Table I: adaptive merge (mui-tare) against TRUST-Explorer (mean ± standard deviation over seeds)")


def table_two(cells, worlds, level_pct):
    return paper_table(cells, worlds, "mtare", [
        ("Exploration time (s)", "exploration_time_s", 1),
        (f"Time to {level_pct:g} % of the explorable volume (s)", "time_to_level_s", 1),
        ("Explored at the end (% of explorable)", "explored_pct", 1),
        ("Local plan runtime (ms)", "local_ms", 2),
        ("Global plan runtime (ms)", "global_ms", 2),
    ], "Table II: cooperative planning (mui-tare) against mTARE (mean ± standard deviation over seeds)")


def table_all(cells, level_pct):
    head = ["world", "N", "strategy", "runs (done/unfinished/failed/missing)", "exploration time (s)",
            f"t({level_pct:g} %) (s)", "explored (%)", "explored (m³)", "local plan (ms)", "global plan (ms)",
            "merges", "wrong", "kB/s per agent (mean, max)", "bus load (%)", "x real time", "wall (s)", "agents stuck"]
    lines = [_row(head), _row(["---"] * len(head))]
    for (w, n, s), c in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1], list(NAMES).index(kv[0][2])
                                                              if kv[0][2] in NAMES else 99)):
        total = len(c.results)
        bw_max = [v for v in c.values("bandwidth_max_kBps") if v is not None]
        lines.append(_row([
            w, str(n), s,
            f"{c.count('complete')}/{c.count('unfinished')}/{c.count('failed')}/{c.count('missing')}",
            fmt_n(c.stat("exploration_time_s"), total),
            fmt_n(c.stat("time_to_level_s"), total),
            fmt(c.stat("explored_pct")),
            fmt(c.stat("explored_m3"), 0),
            fmt(c.stat("local_ms"), 2),
            fmt(c.stat("global_ms"), 2),
            fmt(c.stat("merges")),
            str(sum(v for v in c.values("wrong_merges") if v is not None)),
            ("n/a" if c.stat("bandwidth_kBps")[0] is None else
             f"{c.stat('bandwidth_kBps')[0]:.1f}, {max(bw_max):.1f}"),
            fmt(c.stat("bus_load_pct")),
            fmt(c.stat("speed_x")),
            fmt(c.stat("wall_s"), 0),
            "n/a" if not [v for v in c.values("stuck_agents") if v is not None]
            else str(sum(v for v in c.values("stuck_agents") if v is not None)),
        ]))
    return "\n".join(lines) + "\n"


def targets_table(rows):
    lines = [_row(["target", "measured", "met"]), _row(["---"] * 3)]
    for target, measured, met in rows:
        lines.append(_row([target, measured, met]))
    return "\n".join(lines) + "\n"
