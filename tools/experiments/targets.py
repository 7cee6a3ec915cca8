"""The issue's targets (issue #7), each judged on the aggregated matrix: (target, measured, verdict).

A verdict is "met", "not met", or "not measurable" when the matrix holds no figure for it (e.g. no run
finished exploring within the time cap); the measured column then says what stood in for it."""

from aggregate import mean_sd


def _ratio(cells, world, n, ours, base, key):
    a, b = cells.get((world, n, ours)), cells.get((world, n, base))
    if a is None or b is None:
        return None, None, None
    ma, _, na = a.stat(key)
    mb, _, nb = b.stat(key)
    total = len(a.results)
    if ma is None or mb is None or mb <= 0 or na < total or nb < len(b.results):
        return None, ma, mb
    return ma / mb, ma, mb


def _loose_ratio(cells, world, n, ours, base, key):
    """Ratio of the means over the runs that have the figure (for stand-ins); None when either has none."""
    a, b = cells.get((world, n, ours)), cells.get((world, n, base))
    if a is None or b is None:
        return None, None, None
    ma, mb = a.stat(key)[0], b.stat(key)[0]
    if ma is None or mb is None or mb <= 0:
        return None, ma, mb
    return ma / mb, ma, mb


def _ratio_target(cells, worlds, base, limit, paper, level_pct):
    measured, verdicts = [], []
    for w in worlds:
        for n in (2, 3):
            r, ma, mb = _ratio(cells, w, n, "mui-tare", base, "exploration_time_s")
            if r is not None:
                measured.append(f"{w} N={n}: {r:.2f}x ({ma:.0f} / {mb:.0f} s)")
                verdicts.append(r <= limit)
                continue
            # Stand-ins when no run finished: the time to the level (smaller is better) and the explored
            # volume at the end (larger is better), over the runs that have them.
            if (w, n, "mui-tare") not in cells:
                continue
            verdicts.append(None)
            text = f"{w} N={n}: no complete exploration"
            tr, ta, tb = _loose_ratio(cells, w, n, "mui-tare", base, "time_to_level_s")
            if tr is not None:
                text += f"; time to {level_pct:g} % {tr:.2f}x ({ta:.0f} / {tb:.0f} s)"
            vr, va, vb = _loose_ratio(cells, w, n, "mui-tare", base, "explored_m3")
            if vr is not None:
                text += f"; explored volume at the end {vr:.2f}x ({va:.0f} / {vb:.0f} m3)"
            measured.append(text)
    if not verdicts:
        return "not measurable (no N=2/3 cells)", "not measurable"
    if any(v is None for v in verdicts):
        verdict = "not measurable" if all(v is None for v in verdicts) else "partly measurable"
        if any(v is False for v in verdicts):
            verdict = "not met"
    else:
        verdict = "met" if all(verdicts) else "not met"
    return "; ".join(measured) + f" (paper: {paper})", verdict


def evaluate(cells, worlds, strategies, level_pct):
    rows = []
    # 1. Every strategy >= 95 % of the explorable volume, both worlds, N = 2 and 3; no agent stuck.
    shares, stuck, stuck_runs = [], [], 0
    for (w, n, s), c in cells.items():
        if n in (2, 3):
            shares += [v for v in c.values("explored_pct") if v is not None]
            stuck += [v for v in c.values("stuck_agents") if v is not None]
            stuck_runs += sum(1 for v in c.values("stuck_agents") if v)
    if shares:
        low = min(shares)
        m, _, _ = mean_sd(shares)
        text = f"lowest {low:.1f} %, mean {m:.1f} % over {len(shares)} runs (N=2, 3)"
        if stuck:
            text += f"; agents stuck at the end (no displacement for the stuck time, not told to stop): {sum(stuck)} in {stuck_runs} runs"
        rows.append(("Every strategy explores >= 95 % of the explorable volume (both worlds, N=2 and 3); no agent stuck",
                     text, "met" if low >= 95.0 and not any(stuck) else "not met"))
    else:
        rows.append(("Every strategy explores >= 95 % (N=2, 3)", "no runs with a report", "not measurable"))
    # 2, 3. Exploration time ratios.
    if "mui-tare" in strategies and "mtare" in strategies:
        text, verdict = _ratio_target(cells, worlds, "mtare", 0.75, "0.66x and 0.51x in the garage", level_pct)
        rows.append(("mui-tare exploration time <= 0.75x mtare at N=2 and N=3", text, verdict))
    if "mui-tare" in strategies and "trust" in strategies:
        text, verdict = _ratio_target(cells, worlds, "trust", 0.9, "0.78x at N=2, 0.88x at N=3", level_pct)
        rows.append(("mui-tare exploration time <= 0.9x trust", text, verdict))
    # 4. Wrong merges.
    def merges_of(strategy, world=None):
        total_merges = wrong = runs = 0
        for (w, n, s), c in cells.items():
            if s != strategy or (world is not None and w != world):
                continue
            runs += len(c.with_summary)
            wrong += sum(v for v in c.values("wrong_merges") if v is not None)
            total_merges += sum(v for v in c.values("merges") if v is not None)
        return total_merges, wrong, runs
    if "mui-tare" in strategies:
        m, wr, runs = merges_of("mui-tare")
        rows.append(("Wrong merges: zero for mui-tare over all seeds", f"{wr} wrong of {m} merges in {runs} runs",
                     "not met" if wr > 0 else "met" if m > 0 else "not measurable (no merge happened)"))
    if "smmr" in strategies and "garage" in worlds:
        m, wr, runs = merges_of("smmr", "garage")
        rows.append(("smmr shows some wrong merges in the garage", f"{wr} wrong of {m} merges in {runs} runs",
                     "met" if wr > 0 else "not met" if m > 0 else "not measurable (no merge happened)"))
    # 5. Bandwidth.
    bw = [v for c in cells.values() for v in c.values("bandwidth_max_kBps") if v is not None]
    if bw:
        rows.append(("Bandwidth <= 100 KB/s per agent with default settings (paper: 786 KB/s)",
                     f"highest agent {max(bw):.1f} KB/s, mean {mean_sd(bw)[0]:.1f} KB/s over {len(bw)} runs",
                     "met" if max(bw) <= 100 else "not met"))
    rows.append(("Bandwidth trade-off against exploration time for two or three budgets",
                 "not part of this matrix (one budget, 40 kB/s): the bandwidth study (`--bandwidths`)", "see the study"))
    # 6. Speed of a full-size 3-agent run.
    speeds = [v for (w, n, s), c in cells.items() if n == 3 for v in c.values("speed_x") if v is not None]
    if speeds:
        m, _, _ = mean_sd(speeds)
        rows.append(("A full-size 3-agent run >= 20x real time",
                     f"mean {m:.1f}x, best {max(speeds):.1f}x over {len(speeds)} runs (two runs at a time on the shared machine)",
                     "met" if m >= 20 else "not met"))
    # 7. Faults.
    rows.append(("Faults: 10 % frame loss (<= 25 % slower, nothing unsafe, no wrong merge); a reboot absorbed",
                 "not part of this matrix: the fault study (`--fault-study`)", "see the study"))
    return rows
