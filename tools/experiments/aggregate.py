"""Reads the runs of a matrix and reduces them to figures per (world, agents, strategy).

Pure: paths in, plain values out (no printing). A run is one of
  complete    summary.json with an exploration time
  unfinished  summary.json, exploration_time_s null (time cap or no progress)
  failed      the run was started but left no complete summary.json, and said so (an error in its log)
              or ended with a non-zero status (GNU parallel's joblog)
  missing     never run, or started and not ended (still running, or the matrix was interrupted)
"""

import csv
import math
import os
from dataclasses import dataclass, field

import matrix


@dataclass
class RunResult:
    run: matrix.Run
    status: str
    summary: dict = None
    timeline: list = field(default_factory=list)  # (t_s, explored_m3)
    time_to_level_s: float = None  # first time the explored volume reached the level, None if never

    def value(self, key):
        return None if self.summary is None else self.summary.get(key)


def read_timeline(path):
    rows = []
    try:
        with open(path, encoding="utf-8", newline="") as f:
            for row in csv.DictReader(f):
                try:
                    rows.append((float(row["t_s"]), float(row["explored_m3"])))
                except (KeyError, TypeError, ValueError):
                    continue
    except OSError:
        pass
    return rows


def time_to_volume(timeline, volume_m3):
    for t, v in timeline:
        if v >= volume_m3:
            return t
    return None


def failed_in_joblog(out_dir):
    """Names of the runs GNU parallel's last joblog saw end with a non-zero status or a signal."""
    names = set()
    try:
        with open(os.path.join(out_dir, "joblog"), encoding="utf-8") as f:
            next(f, None)
            for line in f:
                cols = line.rstrip("\n").split("\t")
                if len(cols) > 8 and (cols[6] != "0" or cols[7] != "0") and " --name " in cols[8]:
                    names.add(cols[8].split(" --name ", 1)[1].split(" ", 1)[0].strip("'"))
    except OSError:
        pass
    return names


def _log_says_error(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return "error" in f.read()
    except OSError:
        return False


def read_run(out_dir, run, level_share, failed_names=frozenset()):
    folder = matrix.run_dir(out_dir, run)
    summary = matrix.read_summary(os.path.join(folder, "summary.json"))
    if summary is None:
        failed = run.name in failed_names or _log_says_error(folder + ".log")
        return RunResult(run, "failed" if failed else "missing")
    status = "complete" if summary.get("exploration_time_s") is not None else "unfinished"
    r = RunResult(run, status, summary, read_timeline(os.path.join(folder, "timeline.csv")))
    explorable = summary.get("explorable_volume_m3")
    if explorable:
        r.time_to_level_s = time_to_volume(r.timeline, level_share * explorable)
    return r


def mean_sd(values):
    """(mean, sample standard deviation, count) over the values that are not None."""
    v = [x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return None, None, 0
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return m, sd, len(v)


def _nested(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d if isinstance(d, (int, float)) and not isinstance(d, bool) else None


def per_run_figures(r):
    """The figures of one run that has a summary (None where a figure is absent)."""
    s = r.summary
    explorable = s.get("explorable_volume_m3")
    explored = s.get("explored_volume_m3")
    bw = [x for x in (s.get("bandwidth_kBps_per_agent") or []) if isinstance(x, (int, float))]
    sim_t, wall_t = s.get("sim_time_s"), s.get("wall_time_s")
    robots = _nested_list(s, "extra", "robots")
    stuck = [x.get("stuck_time_s") for x in robots if isinstance(x, dict) and isinstance(x.get("stuck_time_s"), (int, float))]
    # Agents the run's stuck detection held stuck at the end (sim/runner/stuck_detector.hpp); None for
    # reports from before it.
    flags = [x.get("stuck") for x in robots if isinstance(x, dict) and isinstance(x.get("stuck"), bool)]
    return {
        "exploration_time_s": s.get("exploration_time_s"),
        "explored_m3": explored,
        "explored_pct": 100.0 * explored / explorable if explored is not None and explorable else None,
        "time_to_level_s": r.time_to_level_s,
        "local_ms": _nested(s, "plan_local_ms", "mean"),
        "local_median_ms": _nested(s, "plan_local_ms", "median"),
        "local_p99_ms": _nested(s, "plan_local_ms", "p99"),
        "global_ms": _nested(s, "plan_global_ms", "mean"),
        "global_median_ms": _nested(s, "plan_global_ms", "median"),
        "global_p99_ms": _nested(s, "plan_global_ms", "p99"),
        "merges": len(s.get("merges") or []),
        "wrong_merges": s.get("wrong_merges"),
        "bandwidth_kBps": sum(bw) / len(bw) if bw else None,
        "bandwidth_max_kBps": max(bw) if bw else None,
        "bus_load_pct": s.get("bus_load_pct"),
        "speed_x": sim_t / wall_t if sim_t and wall_t else None,
        "wall_s": wall_t,
        "sim_s": sim_t,
        "stuck_max_s": max(stuck) if stuck else None,
        "stuck_agents": sum(flags) if flags else None,
    }


def _nested_list(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return []
        d = d.get(k)
    return d if isinstance(d, list) else []


@dataclass
class Cell:
    """The runs of one (world, agents, strategy) and their figures."""
    world: str
    agents: int
    strategy: str
    results: list

    def count(self, status):
        return sum(1 for r in self.results if r.status == status)

    @property
    def with_summary(self):
        return [r for r in self.results if r.summary is not None]

    def stat(self, key):
        return mean_sd([per_run_figures(r)[key] for r in self.with_summary])

    def values(self, key):
        return [per_run_figures(r)[key] for r in self.with_summary]


def aggregate(out_dir, worlds, agents, strategies, seeds, level_share):
    """{(world, agents, strategy): Cell} over the whole matrix."""
    cells = {}
    failed_names = failed_in_joblog(out_dir)
    for w in worlds:
        for n in agents:
            for s in strategies:
                results = [read_run(out_dir, matrix.Run(w, n, s, k), level_share, failed_names) for k in seeds]
                cells[(w, n, s)] = Cell(w, n, s, results)
    return cells


def mean_timeline(results, step_s=5.0):
    """(t, mean explored m3, count) on a common grid; a run that ended holds its last value."""
    series = [r.timeline for r in results if r.timeline]
    if not series:
        return []
    end = max(s[-1][0] for s in series)
    out = []
    t = 0.0
    while t <= end + 1e-9:
        vals = []
        for s in series:
            v = None
            for ts, vol in s:
                if ts > t + 1e-9:
                    break
                v = vol
            vals.append(v if v is not None else 0.0)
        out.append((t, sum(vals) / len(vals), len(vals)))
        t += step_s
    return out
