"""tumbler_drift.py -- `tumbler drift --fold ... --json` from the analysis scripts beside it.

The one way scripts/ read the drift statistics: the tool's own code computes them (bins, CIs,
fits, peaks, regions), so a script never recomputes a number the report prints.
"""
import json
import subprocess


def drift(tumbler, h5, *options):
    """`tumbler drift H5 --fold OPTIONS... --json`, parsed."""
    out = subprocess.run([tumbler, "drift", h5, "--fold", *options, "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def region(tumbler, h5, lo, hi):
    """The folded passes' mean drift over lo < z/w < hi: {"mean", "ci_half", "n", ...}."""
    return drift(tumbler, h5, "--region", f"{lo},{hi}")["region"]
