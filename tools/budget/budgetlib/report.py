"""Measured figure against budget, one row per task, and the table printed from the rows."""

from .sources import Unavailable

OK, OVER, NA = "OK", "OVER", "n/a"


class Row:
    def __init__(self, task, measured=None, host=None, note=""):
        self.task = task
        self.measured = measured  # scaled for the target class (host timings), None when n/a
        self.host = host          # the figure on this machine before scaling (host timings)
        self.note = note          # why n/a, or how the figure was taken

    @property
    def status(self):
        if self.measured is None:
            return NA
        return OK if self.measured <= self.task.budget else OVER

    @property
    def margin_percent(self):
        """Headroom left: 100 * (budget - measured) / budget (negative when over)."""
        if self.measured is None:
            return None
        return 100.0 * (self.task.budget - self.measured) / self.task.budget


def measure(task, sources, target):
    """The row of one task: its figure from its source, scaled by the target class where it applies."""
    m = task.measure
    try:
        if m["from"] == "bench":
            fig = sources.bench(m["program"], m["line"], m.get("args", []))
            value = fig[task.stat] * task.scale
            note = f"{task.stat} of {fig['runs']} runs of {m['program']}"
        elif m["from"] == "sim":
            value = sources.sim(m["path"], m.get("reduce")) * task.scale
            note = "short sim run"
        elif m["from"] == "mcu":
            value = sources.mcu(m["line"]) * task.scale
            note = "qemu -icount"
        else:  # model
            value = sources.model(m["program"], m["line"], m.get("args", [])) * task.scale
            note = "CAN timing model"
    except Unavailable as e:
        return Row(task, note=str(e))
    factor = target.factor_for(task)
    if factor != 1.0:
        return Row(task, measured=value * factor, host=value, note=note)
    return Row(task, measured=value, note=note)


def to_json(row):
    t = row.task
    return {"task": t.name, "group": t.group, "kind": t.kind, "stat": t.stat, "unit": t.unit,
            "budget": t.budget, "measured": row.measured, "host": row.host,
            "margin_percent": row.margin_percent, "status": row.status, "note": row.note}


def _num(v):
    a = abs(v)
    if a >= 1000:
        return f"{v:,.0f}"
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 0.1:
        return f"{v:.2f}"
    return f"{v:.3g}"


def kind_label(task):
    if task.kind == "host_timing":
        return f"host {task.stat}"
    return {"instructions": "instr (qemu)", "size": "size (mcu)", "model": "model", "sim": "sim"}[task.kind]


def format_table(rows):
    head = ("task", "kind", "budget", "measured", "margin", "status")
    body = []
    for r in rows:
        t = r.task
        budget = f"{_num(t.budget)} {t.unit}"
        if r.measured is None:
            measured, margin = "n/a", ""
        else:
            measured = f"{_num(r.measured)} {t.unit}"
            if r.host is not None:
                measured += f" (host {_num(r.host)})"
            margin = f"{r.margin_percent:+.0f}%"
        body.append((t.name, kind_label(t), budget, measured, margin, r.status))
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    right = {2, 3, 4}

    def line(cells):
        return "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

    out = [line(head), line(tuple("-" * w for w in widths))]
    out += [line(b) for b in body]
    return "\n".join(out)
