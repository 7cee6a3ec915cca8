"""The experiment matrix: which runs there are, what each one's command is, and which are finished.

A run is finished when its report folder holds a complete summary.json (it parses and has every key
the aggregation reads); anything else (no folder, a crash, an interrupted write) is run again.
"""

import json
import os
import shlex
from dataclasses import dataclass

WORLDS = ("campus", "garage")
STRATEGIES = ("mui-tare", "mtare", "trust", "smmr")
AGENTS = (1, 2, 3)
SEEDS = (1, 2, 3, 4, 5)

# The keys of summary.json the aggregation reads (server/report/run_report.hpp).
REQUIRED_KEYS = ("strategy", "agents", "seed", "world", "sim_time_s", "wall_time_s", "exploration_time_s",
                 "explored_volume_m3", "explorable_volume_m3", "merges", "wrong_merges",
                 "bandwidth_kBps_per_agent", "bus_load_pct", "plan_local_ms", "plan_global_ms")


@dataclass(frozen=True)
class Run:
    world: str
    agents: int
    strategy: str
    seed: int

    @property
    def name(self):
        # The same name muitare-sim run gives by default (sim/runner/sim_run.cpp default_name).
        return f"{self.world}-{self.strategy}-{self.agents}-s{self.seed}"


def runs(worlds, agents, strategies, seeds):
    """Every combination. The team runs (2 and more agents, which the targets are about) come first, seed
    by seed, so a matrix stopped early still has every team cell with fewer seeds; within a seed the
    most expensive (most agents) first. The single-agent runs follow, seed by seed."""
    team = [Run(w, n, s, k) for k in seeds for n in sorted((x for x in agents if x > 1), reverse=True)
            for w in worlds for s in strategies]
    single = [Run(w, 1, s, k) for k in seeds if 1 in agents for w in worlds for s in strategies]
    return team + single


def run_dir(out_dir, run):
    return os.path.join(out_dir, "runs", run.name)


def read_summary(path):
    """summary.json as a dict, or None when it is missing, unreadable or lacks a required key."""
    try:
        with open(path, encoding="utf-8") as f:
            j = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(j, dict) or any(k not in j for k in REQUIRED_KEYS):
        return None
    return j


def finished(out_dir, run):
    return read_summary(os.path.join(run_dir(out_dir, run), "summary.json")) is not None


def command(sim, out_dir, run, time_cap_s, extra_args):
    """The shell command of one run; its log goes beside the report folder (runs/<name>.log)."""
    runs_dir = os.path.join(out_dir, "runs")
    args = [sim, "run", run.world, "--agents", str(run.agents), "--strategy", run.strategy, "--seed", str(run.seed),
            "--time-cap", f"{time_cap_s:g}", "--out", runs_dir, "--name", run.name, "--progress", "off"]
    args += extra_args
    log = os.path.join(runs_dir, run.name + ".log")
    return " ".join(shlex.quote(a) for a in args) + " > " + shlex.quote(log) + " 2>&1"
