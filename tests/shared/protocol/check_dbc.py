#!/usr/bin/python3
"""Decodes frames from our encoder (dbc_vectors) with canmatrix and muitare.dbc; compares every signal.

Usage: check_dbc.py DBC_FILE VECTORS_TOOL. Exit 0 = all agree, 1 = a mismatch, 77 = canmatrix missing
(ctest reports that as skipped). Run with Debian's /usr/bin/python3 (python3-canmatrix)."""
import contextlib
import io
import subprocess
import sys

try:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import canmatrix
        import canmatrix.formats
except ImportError:
    print("SKIP: canmatrix is not importable (apt-get install python3-canmatrix; run /usr/bin/python3)")
    sys.exit(77)


def main():
    dbc, tool = sys.argv[1], sys.argv[2]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        db = canmatrix.formats.loadp_flat(dbc)
    lines = subprocess.run([tool], check=True, capture_output=True, text=True).stdout.splitlines()
    checked = 0
    seen = set()
    for line in lines:
        parts = line.split()
        can_id, data = int(parts[0], 16), bytes.fromhex(parts[1])
        expected = dict(kv.split("=") for kv in parts[2:])
        frame = db.frame_by_id(canmatrix.ArbitrationId(id=can_id, extended=True))
        if frame is None:
            print(f"FAIL: no DBC message for id {can_id:08X}")
            return 1
        seen.add(frame.name)
        decoded = frame.decode(data)
        if set(decoded) != set(expected):
            print(f"FAIL: {frame.name}: DBC signals {sorted(decoded)} vs encoder {sorted(expected)}")
            return 1
        for name, want in expected.items():
            got = float(decoded[name].phys_value)
            want = float(want)
            if abs(got - want) > 1e-5 + 1e-6 * abs(want):
                print(f"FAIL: {frame.name}.{name}: canmatrix {got} vs ours {want} (id {can_id:08X} data {parts[1]})")
                return 1
            checked += 1
    missing = {f.name for f in db.frames} - seen
    if missing:
        print(f"FAIL: DBC messages never produced by the encoder: {sorted(missing)}")
        return 1
    print(f"OK: {len(lines)} frames, {checked} signals, {len(seen)} messages agree with canmatrix")
    return 0


if __name__ == "__main__":
    sys.exit(main())
