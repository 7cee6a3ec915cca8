"""Statistics over repeated measurements."""


def quantile(values, q):
    """Linear interpolation between closest ranks (numpy's default); q in [0, 1]."""
    if not values:
        raise ValueError("quantile of no values")
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def median(values):
    return quantile(values, 0.5)


def p99(values):
    return quantile(values, 0.99)
