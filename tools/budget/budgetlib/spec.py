"""budgets.yaml: read with PyYAML and checked field by field, so that a bad file fails with a message
that names the task and the field, before anything is measured."""

import math
import re

import yaml

GROUPS = ("firmware", "server", "bus")
KINDS = ("host_timing", "instructions", "size", "model", "sim")
DETERMINISTIC_KINDS = ("instructions", "size", "model")
STATS = ("median", "p99")
SOURCES = {
    # source: (required keys, optional keys)
    "bench": ({"program", "line"}, {"scale", "args"}),
    "mcu": ({"line"}, {"scale"}),
    "model": ({"program", "line"}, {"scale", "args"}),
    "sim": ({"path"}, {"scale", "reduce"}),
}
# Which sources may feed which kind of figure.
KIND_SOURCES = {
    "host_timing": ("bench", "sim"),
    "instructions": ("mcu",),
    "size": ("mcu",),
    "model": ("model",),
    "sim": ("sim",),
}
TASK_KEYS = {"name", "group", "kind", "stat", "unit", "budget", "measure", "comment"}
TOP_KEYS = {"version", "repeats", "sim", "target_classes", "tasks"}
SIM_KEYS = {"world": str, "agents": int, "strategy": str, "seed": int, "time_cap_s": (int, float)}
NAME_RE = re.compile(r"^[a-z0-9_]+(\.[a-z0-9_]+)*$")
PATH_RE = re.compile(r"^[A-Za-z0-9_]+(\[\*\])?(\.[A-Za-z0-9_]+(\[\*\])?)*$")


class SpecError(Exception):
    """budgets.yaml is unreadable or does not follow the schema (the tool exits 2)."""


class Task:
    def __init__(self, d):
        self.name = d["name"]
        self.group = d["group"]
        self.kind = d["kind"]
        self.stat = d.get("stat")
        self.unit = d["unit"]
        self.budget = float(d["budget"])
        self.measure = d["measure"]
        self.comment = d["comment"]

    @property
    def source(self):
        return self.measure["from"]

    @property
    def scale(self):
        return float(self.measure.get("scale", 1.0))

    @property
    def deterministic(self):
        return self.kind in DETERMINISTIC_KINDS


class TargetClass:
    """A CPU class: host timings of the tasks in `groups` are multiplied by `factor` on it."""

    def __init__(self, name, factor, comment, groups):
        self.name = name
        self.factor = factor
        self.comment = comment
        self.groups = groups

    def factor_for(self, task):
        return self.factor if task.kind == "host_timing" and task.group in self.groups else 1.0


class Spec:
    def __init__(self, repeats, sim, classes, tasks):
        self.repeats = repeats
        self.sim = sim
        self.classes = classes  # name -> TargetClass
        self.tasks = tasks


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_measure(where, kind, m):
    if not isinstance(m, dict):
        raise SpecError(f"{where}: 'measure' must be a mapping with a 'from' key")
    src = m.get("from")
    if src not in SOURCES:
        raise SpecError(f"{where}: unknown measure source {src!r} (one of {', '.join(SOURCES)})")
    if src not in KIND_SOURCES[kind]:
        raise SpecError(f"{where}: a {kind} figure cannot come from '{src}' (allowed: {', '.join(KIND_SOURCES[kind])})")
    required, optional = SOURCES[src]
    missing = required - set(m)
    if missing:
        raise SpecError(f"{where}: measure from {src} needs {', '.join(sorted(missing))}")
    extra = set(m) - required - optional - {"from"}
    if extra:
        raise SpecError(f"{where}: unknown measure key(s) {', '.join(sorted(extra))}")
    for key in ("program", "line", "path"):
        if key in m and (not isinstance(m[key], str) or not m[key]):
            raise SpecError(f"{where}: measure.{key} must be a non-empty string")
    if "line" in m and not NAME_RE.match(m["line"]):
        raise SpecError(f"{where}: measure.line {m['line']!r} is not a BENCH name")
    if "path" in m and not PATH_RE.match(m["path"]):
        raise SpecError(f"{where}: measure.path {m['path']!r} is not a path like a.b or a[*].b")
    if "scale" in m and (not _number(m["scale"]) or m["scale"] <= 0):
        raise SpecError(f"{where}: measure.scale must be a positive number")
    if "args" in m and (not isinstance(m["args"], list) or not all(isinstance(a, str) for a in m["args"])):
        raise SpecError(f"{where}: measure.args must be a list of strings")
    if "reduce" in m and m["reduce"] != "max":
        raise SpecError(f"{where}: measure.reduce must be 'max'")
    if src == "sim" and ("[*]" in m["path"]) != ("reduce" in m):
        raise SpecError(f"{where}: a path with [*] needs reduce: max (and only such a path)")


def _check_task(i, d):
    if not isinstance(d, dict):
        raise SpecError(f"tasks[{i}]: must be a mapping")
    name = d.get("name")
    if not isinstance(name, str) or not NAME_RE.match(name):
        raise SpecError(f"tasks[{i}]: 'name' must be a dotted lower-case name, got {name!r}")
    where = f"task {name}"
    unknown = set(d) - TASK_KEYS
    if unknown:
        raise SpecError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    missing = (TASK_KEYS - {"stat"}) - set(d)
    if missing:
        raise SpecError(f"{where}: missing {', '.join(sorted(missing))}")
    if d["group"] not in GROUPS:
        raise SpecError(f"{where}: unknown group {d['group']!r} (one of {', '.join(GROUPS)})")
    if d["kind"] not in KINDS:
        raise SpecError(f"{where}: unknown kind {d['kind']!r} (one of {', '.join(KINDS)})")
    if d["kind"] == "host_timing":
        if d.get("stat") not in STATS:
            raise SpecError(f"{where}: a host_timing task needs stat: median or p99")
    elif "stat" in d:
        raise SpecError(f"{where}: 'stat' applies to host_timing tasks only")
    if not _number(d["budget"]) or d["budget"] <= 0:
        raise SpecError(f"{where}: budget must be a positive number, got {d['budget']!r}")
    if not isinstance(d["unit"], str) or not d["unit"]:
        raise SpecError(f"{where}: unit must be a non-empty string")
    if not isinstance(d["comment"], str) or not d["comment"].strip():
        raise SpecError(f"{where}: comment must say where the budget comes from")
    _check_measure(where, d["kind"], d["measure"])
    return Task(d)


def parse(text, origin="budgets.yaml"):
    """Parses and checks the text of a budgets file; raises SpecError."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise SpecError(f"{origin}: not valid YAML: {e}".replace("\n", " ")) from None
    if not isinstance(doc, dict):
        raise SpecError(f"{origin}: the top level must be a mapping")
    unknown = set(doc) - TOP_KEYS
    if unknown:
        raise SpecError(f"{origin}: unknown top-level key(s) {', '.join(sorted(unknown))}")
    if doc.get("version") != 1:
        raise SpecError(f"{origin}: version must be 1, got {doc.get('version')!r}")
    repeats = doc.get("repeats", 11)
    if not isinstance(repeats, int) or isinstance(repeats, bool) or not 1 <= repeats <= 1000:
        raise SpecError(f"{origin}: repeats must be an integer in 1..1000")

    sim = doc.get("sim")
    if not isinstance(sim, dict):
        raise SpecError(f"{origin}: 'sim' must be a mapping ({', '.join(SIM_KEYS)})")
    for key, typ in SIM_KEYS.items():
        if key not in sim or not isinstance(sim[key], typ) or isinstance(sim[key], bool):
            raise SpecError(f"{origin}: sim.{key} missing or of the wrong type")
    if set(sim) - set(SIM_KEYS):
        raise SpecError(f"{origin}: unknown sim key(s) {', '.join(sorted(set(sim) - set(SIM_KEYS)))}")
    if not 1 <= sim["agents"] <= 32 or not sim["time_cap_s"] > 0:
        raise SpecError(f"{origin}: sim.agents must be 1..32 and sim.time_cap_s positive")

    raw_classes = doc.get("target_classes")
    if not isinstance(raw_classes, dict) or "host" not in raw_classes:
        raise SpecError(f"{origin}: target_classes must be a mapping that includes 'host'")
    classes = {}
    for name, c in raw_classes.items():
        if not isinstance(c, dict) or not _number(c.get("factor")) or c["factor"] <= 0:
            raise SpecError(f"{origin}: target class {name!r} needs a positive factor")
        if not isinstance(c.get("comment"), str) or set(c) - {"factor", "comment", "groups"}:
            raise SpecError(f"{origin}: target class {name!r} needs factor and comment (the reasoning), "
                            f"optionally groups, nothing else")
        groups = c.get("groups", ["firmware", "server"])
        if not isinstance(groups, list) or not groups or any(g not in GROUPS for g in groups):
            raise SpecError(f"{origin}: target class {name!r}: groups must be a list of {', '.join(GROUPS)}")
        classes[str(name)] = TargetClass(str(name), float(c["factor"]), c["comment"], tuple(groups))

    raw_tasks = doc.get("tasks")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        raise SpecError(f"{origin}: 'tasks' must be a non-empty list")
    tasks = [_check_task(i, d) for i, d in enumerate(raw_tasks)]
    seen = set()
    for t in tasks:
        if t.name in seen:
            raise SpecError(f"{origin}: task {t.name} appears twice")
        seen.add(t.name)
    return Spec(repeats, sim, classes, tasks)


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise SpecError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    return parse(text, path)
