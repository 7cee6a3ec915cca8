"""Where the figures come from: the existing bench programs (run repeatedly), firmware/mcu/run (the
Cortex-M4 image under qemu -icount), bench-budget (the bus model) and one short muitare-sim run. Each
source runs at most once per distinct request and caches what it read; a source that cannot run says
why instead of failing (the task's row then reads n/a)."""

import json
import os
import re
import subprocess
import shutil

from . import stats

BENCH_RE = re.compile(r"^BENCH (\S+) (\S+)(?: (.*))?$")


class Unavailable(Exception):
    """A figure could not be measured here (a missing program or tool, a failed run)."""


def parse_bench_lines(text):
    """{name: value} of every well-formed 'BENCH <name> <value> <unit>' line."""
    out = {}
    for line in text.splitlines():
        m = BENCH_RE.match(line.strip())
        if not m:
            continue
        try:
            value = float(m.group(2))
        except ValueError:
            continue
        out[m.group(1)] = value
    return out


def _tail(text, n=5):
    lines = [l for l in text.splitlines() if l.strip()]
    return " | ".join(lines[-n:])


class Sources:
    def __init__(self, root, build, spec, mcu_build, log):
        self.root = root
        self.build = build
        self.spec = spec
        self.mcu_build = mcu_build
        self.log = log  # progress messages (stderr)
        self._bench = {}  # (program, args) -> {line: [samples]}
        self._once = {}   # (program, args) -> {line: value} for the model
        self._mcu = None
        self._sim = None

    # ------------------------------------------------------------------ helpers
    def _program(self, name):
        path = name if os.path.isabs(name) else os.path.join(self.build, "bin", name)
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            raise Unavailable(f"{path} not built (build it: cmake --build {self.build} --target {os.path.basename(name)})")
        return path

    def _run(self, argv, only=None, timeout=600):
        env = dict(os.environ)
        if only is not None:
            env["MUITARE_BENCH_ONLY"] = only
        try:
            p = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=timeout, errors="replace")
        except subprocess.TimeoutExpired:
            raise Unavailable(f"{os.path.basename(argv[0])} did not finish within {timeout} s") from None
        except OSError as e:
            raise Unavailable(f"{argv[0]}: {e.strerror}") from None
        return p

    # ------------------------------------------------------------------ bench: repeated runs
    def bench_samples(self, program, line, args=()):
        """The value of BENCH `line` in each of `repeats` runs of `program`."""
        key = (program, tuple(args))
        lines = self._bench.setdefault(key, {})
        if len(lines.get(line, [])) < self.spec.repeats:
            path = self._program(program)
            self.log(f"budget: {os.path.basename(path)} x{self.spec.repeats} ({line})")
            for _ in range(self.spec.repeats):
                p = self._run([path, *args], only=line)
                if p.returncode != 0:
                    raise Unavailable(f"{os.path.basename(path)} exited with {p.returncode}: {_tail(p.stderr)}")
                for name, value in parse_bench_lines(p.stdout).items():
                    lines.setdefault(name, []).append(value)
                if line not in lines:
                    raise Unavailable(f"{os.path.basename(path)} printed no 'BENCH {line}' line")
        return list(lines[line])

    def bench(self, program, line, args=()):
        s = self.bench_samples(program, line, args)
        return {"median": stats.median(s), "p99": stats.p99(s), "runs": len(s)}

    # ------------------------------------------------------------------ model: one run
    def model(self, program, line, args=()):
        key = (program, tuple(args))
        if key not in self._once:
            path = self._program(program)
            self.log(f"budget: {os.path.basename(path)} {' '.join(args)}")
            p = self._run([path, *args])
            if p.returncode != 0:
                raise Unavailable(f"{os.path.basename(path)} exited with {p.returncode}: {_tail(p.stderr)}")
            self._once[key] = parse_bench_lines(p.stdout)
        if line not in self._once[key]:
            raise Unavailable(f"{os.path.basename(program)} printed no 'BENCH {line}' line")
        return self._once[key][line]

    # ------------------------------------------------------------------ mcu: firmware/mcu/run
    def mcu(self, line):
        if self._mcu is None:
            script = os.path.join(self.root, "firmware", "mcu", "run")
            self.log(f"budget: firmware/mcu/run {self.mcu_build} (Cortex-M4 image under qemu -icount)")
            p = self._run([script, self.mcu_build], timeout=900)
            # 0: ok; 3: over one of the script's own limits (the figures are still printed and checked
            # here); 2: tools missing; 1, 4: build, run or golden failure, forbidden symbol.
            if p.returncode == 2:
                self._mcu = Unavailable(f"ARM tools missing: {_tail(p.stderr, 2)}")
            elif p.returncode not in (0, 3):
                self._mcu = Unavailable(f"firmware/mcu/run exited with {p.returncode}: {_tail(p.stderr, 3)}")
            else:
                self._mcu = parse_bench_lines(p.stdout)
        if isinstance(self._mcu, Unavailable):
            raise self._mcu
        if line not in self._mcu:
            raise Unavailable(f"firmware/mcu/run printed no 'BENCH {line}' line")
        return self._mcu[line]

    # ------------------------------------------------------------------ sim: one short run
    def sim_summary(self):
        if self._sim is None:
            try:
                self._sim = self._run_sim()
            except Unavailable as e:
                self._sim = e
        if isinstance(self._sim, Unavailable):
            raise self._sim
        return self._sim

    def _run_sim(self):
        s = self.spec.sim
        path = self._program("muitare-sim")
        out = os.path.join(self.build, "budget")  # the report stays there for a look: BUILD/budget/sim
        shutil.rmtree(os.path.join(out, "sim"), ignore_errors=True)
        os.makedirs(out, exist_ok=True)
        argv = [path, "run", s["world"], "--agents", str(s["agents"]), "--strategy", s["strategy"],
                "--seed", str(s["seed"]), "--time-cap", str(s["time_cap_s"]), "--out", out,
                "--name", "sim", "--progress", "off"]
        self.log(f"budget: muitare-sim run {s['world']} --agents {s['agents']} --strategy {s['strategy']} "
                 f"--time-cap {s['time_cap_s']} (report in {out}/sim)")
        p = self._run(argv, timeout=900)
        summary = os.path.join(out, "sim", "summary.json")
        if p.returncode != 0 or not os.path.isfile(summary):
            raise Unavailable(f"muitare-sim run exited with {p.returncode}: {_tail(p.stderr, 3)}")
        try:
            with open(summary, encoding="utf-8") as f:
                return json.load(f)
        except (OSError, ValueError) as e:
            raise Unavailable(f"{summary}: unreadable ({e})") from None

    def sim(self, path, reduce=None):
        return lookup(self.sim_summary(), path, reduce)


def lookup(doc, path, reduce=None):
    """The number at `path` ('a.b', 'a[*].b' over every list element, reduced by max) in a JSON value."""
    values = [doc]
    for part in path.split("."):
        star = part.endswith("[*]")
        key = part[:-3] if star else part
        nxt = []
        for v in values:
            if not isinstance(v, dict) or key not in v:
                raise Unavailable(f"summary.json has no '{path}'")
            v = v[key]
            if star:
                if not isinstance(v, list) or not v:
                    raise Unavailable(f"summary.json: '{key}' in '{path}' is not a non-empty list")
                nxt.extend(v)
            else:
                nxt.append(v)
        values = nxt
    nums = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if len(nums) != len(values):
        raise Unavailable(f"summary.json: '{path}' is not a number (null: not measured in this run)")
    if reduce == "max":
        return max(nums)
    return nums[0]
