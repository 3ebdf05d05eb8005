#!/usr/bin/python3
"""bed_slide.py -- how much of the wall drift per pass is the bed sliding along the wall.

For each observation file (a `tumbler observe --passes` output with the `dz_stay` column of the
passes table), splits every pass's dz (entry rule: from one stay's entry to the next's) into
  dz_stay  the axial slide while the bead sat in the fixed bed (the stay's exit z - entry z), and
  dz_flow  = dz - dz_stay, the pass's own displacement from leaving the bed to re-entering it,
and gives the folded mean of each over the z/w regions asked for, with the same statistics as
`tumbler drift --fold --region` (it is run on copies of the file with dz replaced).

Usage: /usr/bin/python3 scripts/bed_slide.py [--tumbler BIN] [--regions 0.1,0.4 0.2,0.8 ...] OBS.h5 ...
Needs python3-h5py (Debian).
"""
import argparse
import os
import shutil
import sys
import tempfile

import h5py

from tumbler_drift import region  # scripts/tumbler_drift.py (a script's own folder is on sys.path)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tumbler", default=os.path.join(ROOT, "build/release/app/tumbler"))
    ap.add_argument("--regions", nargs="+", default=["0.1,0.4", "0.2,0.8", "0.9,1"])
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bed_slide_")
    try:
        for f in a.files:
            with h5py.File(f, "r") as h:
                if "dz_stay" not in h["observations/passes"]:
                    sys.exit(f"bed_slide: {f}: passes table has no dz_stay (observe it again with a current tumbler)")
                dz = h["observations/passes/dz"][:]
                stay = h["observations/passes/dz_stay"][:]
            parts = {"dz": dz, "dz_stay": stay, "dz_flow": dz - stay}
            print(f"{os.path.basename(f)} ({dz.size} passes; Δz/d folded, mean ± 95 % CI)")
            for name, values in parts.items():
                copy = os.path.join(tmp, name + ".h5")
                shutil.copyfile(f, copy)
                with h5py.File(copy, "r+") as h:
                    h["observations/passes/dz"][...] = values
                cells = []
                for r in a.regions:
                    lo, hi = (float(x) for x in r.split(","))
                    g = region(a.tumbler, copy, lo, hi)
                    cells.append(f"{lo:g}-{hi:g}: {g['mean']:+.2f} ± {g['ci_half']:.2f} (n {g['n']})")
                print(f"  {name:8s} " + "; ".join(cells))
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
