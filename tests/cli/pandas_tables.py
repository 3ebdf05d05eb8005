"""Every observation table of a tumbler file into pandas, two ways, against the file read
with h5py's low-level types:
  1. the helper docs/formats.md gives (h5py + pandas, columns in the `columns` order);
  2. `tumbler info FILE --table NAME --csv` read by pandas.read_csv.
Both must give the same column order, dtypes (float64, int64, bool) and values, bitwise
(NaN where the file has NaN). With a third argument EXPECTED.json (a table written by the
test with known values), that table must also equal the expected values.

Usage: /usr/bin/python3 pandas_tables.py TUMBLER_BIN FILE.h5 [EXPECTED.json]
"""
import io
import json
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd


# --- the helper of docs/formats.md (kept identical) ---------------------------------------
def read_table(path, name):
    with h5py.File(path, "r") as f:
        g = f["observations"][name]
        return pd.DataFrame({c: g[c][()] for c in g.attrs["columns"]})
# -----------------------------------------------------------------------------------------


def fail(msg):
    print("FAIL " + msg)
    sys.exit(1)


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    return np.array_equal(a, b)


def main(tumbler, path, expected_path=None):
    with h5py.File(path, "r") as f:
        names = [n for n, g in f["observations"].items() if isinstance(g, h5py.Group) and "columns" in g.attrs]
        raw = {}
        for n in names:
            g = f["observations"][n]
            raw[n] = [(c, g[c][()], g[c].dtype) for c in g.attrs["columns"]]
    if not names:
        fail("no tables in " + path)
    for n in names:
        helper = read_table(path, n)
        out = subprocess.run([tumbler, "info", path, "--table", n, "--csv"], capture_output=True, text=True)
        if out.returncode != 0:
            fail("%s: tumbler info --csv exited %d: %s" % (n, out.returncode, out.stderr))
        csv = pd.read_csv(io.StringIO(out.stdout), float_precision="round_trip")  # exact, as docs/formats.md says
        cols = [c for c, _, _ in raw[n]]
        for label, df in (("helper", helper), ("csv", csv)):
            if list(df.columns) != cols:
                fail("%s (%s): columns %r, file %r" % (n, label, list(df.columns), cols))
            if len(df) == 0:
                continue  # an empty CSV carries no dtypes
            for c, values, dtype in raw[n]:
                kind = "b" if h5py.check_enum_dtype(dtype) is not None or dtype.kind == "b" else dtype.kind
                want = {"f": np.float64, "i": np.int64, "b": np.bool_}[kind]
                if df[c].dtype != want:
                    fail("%s.%s (%s): dtype %s, expected %s" % (n, c, label, df[c].dtype, np.dtype(want)))
                if not same(df[c].to_numpy(), values.astype(want)):
                    fail("%s.%s (%s): values differ from the file's" % (n, c, label))
        print("PASS %s: %d rows, %d columns (%s)" % (n, len(helper), len(cols),
                                                      ", ".join("%s:%s" % (c, helper[c].dtype) for c in cols)))
    if expected_path:
        exp = json.load(open(expected_path))
        df = read_table(path, exp["table"])
        csv = pd.read_csv(io.StringIO(subprocess.run([tumbler, "info", path, "--table", exp["table"], "--csv"],
                                                     capture_output=True, text=True, check=True).stdout),
                          float_precision="round_trip")
        for label, d in (("helper", df), ("csv", csv)):
            for c, spec in exp["columns"].items():
                want = np.array([np.nan if v is None else v for v in spec["values"]], dtype=spec["dtype"])
                if d[c].dtype != want.dtype or not same(d[c].to_numpy(), want):
                    fail("%s.%s (%s): %r (%s), expected %r (%s)" % (exp["table"], c, label, d[c].tolist(), d[c].dtype,
                                                                  want.tolist(), want.dtype))
        print("PASS %s: the known values, bitwise, through both" % exp["table"])


if __name__ == "__main__":
    main(*sys.argv[1:])
