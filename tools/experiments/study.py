"""Studies over variants of one matrix: the same runs with other run flags (a keyframe budget, faults),
each variant a matrix of its own in OUT/<label>/, compared side by side.

  bandwidth  --bandwidths 2000,5000,40000: the firmware keyframe budget per agent (B/s) against
             exploration time and merges (the issue's "trade-off for two or three budgets")
  faults     --fault-study: no faults, --loss P, --reboot 1@T (the issue's fault targets)

Pure apart from reading the run folders through aggregate: cells in, Markdown text out.
"""

from dataclasses import dataclass

import aggregate
import tables

DEFAULT_BUDGET = 40000  # muitare-sim run's default keyframe budget (sim/runner/run_options.hpp)


@dataclass(frozen=True)
class Variant:
    label: str       # folder name under OUT, and the column title
    sim_args: tuple  # muitare-sim run flags of this variant


def bandwidth_variants(budgets):
    return [Variant("default" if b == DEFAULT_BUDGET else f"bw-{b}", () if b == DEFAULT_BUDGET else ("--bandwidth", str(b)))
            for b in budgets]


def fault_variants(loss, reboot_robot, reboot_at_s):
    return [Variant("default", ()),
            Variant(f"loss-{loss:g}", ("--loss", f"{loss:g}")),
            Variant(f"reboot-{reboot_robot}@{reboot_at_s:g}", ("--reboot", f"{reboot_robot}@{reboot_at_s:g}"))]


def _get(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d


def _num(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def fault_figures(r):
    """The fault figures of one run with a summary (None where absent)."""
    s = r.summary
    fr = _get(s, "extra", "fault_response") or {}
    fi = _get(s, "extra", "faults_injected") or {}
    fw = s.get("firmware") if isinstance(s.get("firmware"), list) else []
    started = sum(_num(f.get("server_messages_started")) or 0 for f in fw if isinstance(f, dict))
    seen = sum(_num(f.get("paths_seen_by_tap")) or 0 for f in fw if isinstance(f, dict))
    not_running = sum(_num(f.get("paths_rejected_not_running")) or 0 for f in fw if isinstance(f, dict))
    robots = _get(s, "extra", "robots") or []
    reboots = fr.get("reboots") if isinstance(fr.get("reboots"), list) else []
    return {
        "lost": _num(fi.get("lost")),
        "paths_started": started,
        "paths_delivered": seen,
        "rejected_malformed": _num(fr.get("firmware_paths_rejected_malformed")),
        "rejected_not_running": not_running,
        "acted_on_corrupt": _num(fr.get("corrupt_paths_acted_on")),
        "watchdog_stops": _num(fr.get("firmware_watchdog_stops")),
        "stuck_agents": sum(1 for x in robots if isinstance(x, dict) and x.get("stuck") is True),
        "reboots": len(reboots),
        "rejoined": sum(1 for x in reboots if isinstance(x, dict) and x.get("rejoined_s") is not None),
        "rejoin_after_s": [x["rejoined_s"] - x["time_s"] for x in reboots
                           if isinstance(x, dict) and _num(x.get("rejoined_s")) is not None and _num(x.get("time_s")) is not None],
        "merged_again": sum(1 for x in reboots if isinstance(x, dict) and x.get("merged_again_s") is not None),
        "merged_again_wrong": sum(1 for x in reboots if isinstance(x, dict) and x.get("merged_again_wrong") is True),
        "remerge_after_s": [x["remerge_after_s"] for x in reboots if isinstance(x, dict) and _num(x.get("remerge_after_s")) is not None],
        # Session 5: keyframes that reached the server whole or partial, and chunks the agents re-sent.
        "keyframes_complete": _num(fr.get("server_keyframes_complete")),
        "keyframes_partial": _num(fr.get("server_keyframes_partial")),
        "chunks_resent": _num(fr.get("firmware_chunks_resent")),
    }


def _row(cells):
    return "| " + " | ".join(cells) + " |"


def _sum(cell, key):
    return sum(fault_figures(r)[key] or 0 for r in cell.with_summary)


def _lists(cell, key):
    out = []
    for r in cell.with_summary:
        out += fault_figures(r)[key]
    return out


def _common_block(c, level_pct):
    total = len(c.results)
    bw_max = [v for v in c.values("bandwidth_max_kBps") if v is not None]
    return [f"{c.count('complete')}/{total}",
            tables.fmt_n(c.stat("exploration_time_s"), total),
            tables.fmt_n(c.stat("time_to_level_s"), total),
            tables.fmt(c.stat("explored_pct")),
            tables.fmt(c.stat("merges")),
            str(sum(v for v in c.values("wrong_merges") if v is not None)),
            "n/a" if c.stat("bandwidth_kBps")[0] is None else f"{c.stat('bandwidth_kBps')[0]:.1f} ({max(bw_max):.1f})",
            str(sum(fault_figures(r)["stuck_agents"] for r in c.with_summary))]


COMMON_HEAD = ["complete", "exploration time (s)", "t({level} %) (s)", "explored (%)", "merges", "wrong",
               "kB/s per agent (max)", "agents stuck"]


def study_table(variant_cells, variants, worlds, agents, strategies, level_pct, faults):
    """One row per (world, N, strategy, variant)."""
    head = ["world", "N", "strategy", "variant"] + [h.format(level=f"{level_pct:g}") for h in COMMON_HEAD]
    if faults:
        head += ["frames lost", "paths delivered / sent", "rejected (CRC, malformed)", "refused (agent not started)",
                 "corrupt paths acted on", "watchdog stops", "reboots rejoined", "rejoin after (s)",
                 "merged again", "re-merge after (s)", "keyframes whole / partial", "chunks re-sent"]
    lines = [_row(head), _row(["---"] * len(head))]
    for w in worlds:
        for n in agents:
            for s in strategies:
                for v in variants:
                    c = variant_cells[v.label].get((w, n, s))
                    if c is None:
                        continue
                    row = [w, str(n), s, v.label] + _common_block(c, level_pct)
                    if faults:
                        started, delivered = _sum(c, "paths_started"), _sum(c, "paths_delivered")
                        rejoin, remerge = _lists(c, "rejoin_after_s"), _lists(c, "remerge_after_s")
                        reboots = _sum(c, "reboots")
                        row += [str(_sum(c, "lost")),
                                f"{delivered} / {started}" + (f" ({100.0 * delivered / started:.0f} %)" if started else ""),
                                str(_sum(c, "rejected_malformed")), str(_sum(c, "rejected_not_running")),
                                str(_sum(c, "acted_on_corrupt")), str(_sum(c, "watchdog_stops")),
                                f"{_sum(c, 'rejoined')}/{reboots}" if reboots else "-",
                                tables.fmt(aggregate.mean_sd(rejoin)) if rejoin else "-",
                                (f"{_sum(c, 'merged_again')}/{reboots}" + (f" ({_sum(c, 'merged_again_wrong')} wrong)"
                                                                            if _sum(c, 'merged_again_wrong') else ""))
                                if reboots else "-",
                                tables.fmt(aggregate.mean_sd(remerge)) if remerge else "-",
                                f"{_sum(c, 'keyframes_complete')} / {_sum(c, 'keyframes_partial')}",
                                str(_sum(c, "chunks_resent"))]
                    lines.append(_row(row))
    return "\n".join(lines) + "\n"


def _paired_ratio(base_cell, other_cell, key):
    """Mean over seeds that have the figure in both of other/base, and how many pairs there were."""
    by_seed = {r.run.seed: aggregate.per_run_figures(r)[key] for r in base_cell.with_summary}
    ratios = []
    for r in other_cell.with_summary:
        b, o = by_seed.get(r.run.seed), aggregate.per_run_figures(r)[key]
        if b and o is not None:
            ratios.append(o / b)
    return (sum(ratios) / len(ratios) if ratios else None), len(ratios)


def fault_targets(variant_cells, variants, worlds, agents, strategies, level_pct):
    """The issue's fault targets judged on the study: (target, measured, verdict) rows."""
    base, loss, reboot = variants[0], variants[1], variants[2]
    rows = []
    keys = [(w, n, s) for w in worlds for n in agents for s in strategies if (w, n, s) in variant_cells[base.label]]
    # Completes (the server declares it) and at most 25 % slower to the level.
    parts, verdicts = [], []
    for k in keys:
        b, l = variant_cells[base.label][k], variant_cells[loss.label][k]
        done_b, done_l = b.count("complete"), l.count("complete")
        reached_l = sum(1 for v in l.values("time_to_level_s") if v is not None)
        ratio, pairs = _paired_ratio(b, l, "time_to_level_s")
        txt = f"{k[0]} N={k[1]}: complete {done_l}/{len(l.results)} (without loss {done_b}/{len(b.results)}), " \
              f"{reached_l}/{len(l.results)} reached {level_pct:g} %"
        if ratio is not None:
            txt += f", time to it {ratio:.2f}x ({pairs} seed pairs)"
        parts.append(txt)
        verdicts.append(done_l == len(l.results) and reached_l == len(l.results) and ratio is not None and ratio <= 1.25)
    rows.append((f"Faults: with {loss.label} exploration still completes, at most 25 % slower (time to {level_pct:g} %)",
                 "; ".join(parts) if parts else "no runs", "met" if parts and all(verdicts) else "not met" if parts else "not measurable"))
    # Nothing unsafe: no corrupt path followed; what reached the robots and what they rejected.
    acted = sum(_sum(variant_cells[v.label][k], "acted_on_corrupt") for v in variants for k in keys)
    rejected = sum(_sum(variant_cells[loss.label][k], "rejected_malformed") for k in keys)
    delivered = sum(_sum(variant_cells[loss.label][k], "paths_delivered") for k in keys)
    started = sum(_sum(variant_cells[loss.label][k], "paths_started") for k in keys)
    rows.append(("Faults: nothing unsafe (no robot acts on a corrupt path)",
                 f"{acted} corrupt paths acted on; with {loss.label}: {delivered} of {started} paths arrived whole, "
                 f"{rejected} rejected by the agents' checks (CRC, content)", "met" if acted == 0 else "not met"))
    wrong = sum(v for k in keys for v in variant_cells[loss.label][k].values("wrong_merges") if v is not None)
    merges = sum(v for k in keys for v in variant_cells[loss.label][k].values("merges") if v is not None)
    rows.append((f"Faults: no wrong merge with {loss.label}", f"{wrong} wrong of {merges} merges",
                 "not met" if wrong else "met" if merges else "not measurable (no merge happened)"))
    reboots = sum(_sum(variant_cells[reboot.label][k], "reboots") for k in keys)
    rejoined = sum(_sum(variant_cells[reboot.label][k], "rejoined") for k in keys)
    merged = sum(_sum(variant_cells[reboot.label][k], "merged_again") for k in keys)
    merged_wrong = sum(_sum(variant_cells[reboot.label][k], "merged_again_wrong") for k in keys)
    remerge = [x for k in keys for x in _lists(variant_cells[reboot.label][k], "remerge_after_s")]
    txt = f"{reboots} reboots: {rejoined} rejoined as a new session, {merged} merged again"
    if remerge:
        m, sd, _ = aggregate.mean_sd(remerge)
        txt += f" ({m:.0f} ± {sd:.0f} s after the reboot)"
    if merged_wrong:
        txt += f", of which {merged_wrong} first merged wrongly"
    ok = reboots and rejoined == reboots and merged == reboots and merged_wrong == 0
    rows.append(("Faults: an agent reboot is absorbed (rejoins as a new segment, merged again)", txt,
                 "met" if ok else "not met" if reboots else "not measurable"))
    return rows


def bandwidth_summary(variant_cells, variants, worlds, agents, strategies):
    """One line per variant over all its cells: complete runs, mean explored share, merges, kB/s."""
    out = []
    for v in variants:
        cells = [variant_cells[v.label].get((w, n, s)) for w in worlds for n in agents for s in strategies]
        cells = [c for c in cells if c is not None]
        runs = sum(len(c.results) for c in cells)
        done = sum(c.count("complete") for c in cells)
        shares = [x for c in cells for x in c.values("explored_pct") if x is not None]
        merges = sum(x for c in cells for x in c.values("merges") if x is not None)
        bw = [x for c in cells for x in c.values("bandwidth_kBps") if x is not None]
        out.append(f"- `{v.label}`: {done}/{runs} complete, explored {aggregate.mean_sd(shares)[0] or 0:.1f} % on "
                   f"average, {merges} merges, {aggregate.mean_sd(bw)[0] or 0:.1f} kB/s per agent")
    return "\n".join(out) + "\n"
