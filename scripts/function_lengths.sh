#!/usr/bin/env bash
# Lists the C++ functions of the repository longer than a limit, longest first:
#
#   bash scripts/function_lengths.sh [LIMIT]      (default 100 lines)
#
# One line per function: lines (from the line that names it to its closing brace, comments and
# blank lines included), file:line, scope::name. Functions are found by universal-ctags (Debian
# `universal-ctags`), so the rule is the same on every run: a definition's first to last line.
# Prints the count at the end; exits 0 (a report, not a gate).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
LIMIT="${1:-100}"
command -v ctags >/dev/null || { echo "function_lengths: needs universal-ctags (apt install universal-ctags)" >&2; exit 2; }
git ls-files '*.cpp' '*.cc' '*.h' '*.hpp' |
  ctags --output-format=json --fields=+ne --kinds-c++=f --language-force=C++ -L - -o - 2>/dev/null |
  /usr/bin/python3 -c '
import json, sys
limit = int(sys.argv[1])
rows = []
for line in sys.stdin:
    t = json.loads(line)
    if t.get("_type") != "tag" or "end" not in t:
        continue
    n = t["end"] - t["line"] + 1
    if n > limit:
        scope = t.get("scope", "")
        scope = "::".join(p for p in scope.split("::") if not p.startswith("__anon") and p != "tumbler")
        rows.append((n, "%s:%d" % (t["path"], t["line"]), (scope + "::" if scope else "") + t["name"]))
for n, where, name in sorted(rows, key=lambda r: (-r[0], r[1])):
    print("%5d  %-48s %s" % (n, where, name))
print("%d functions over %d lines" % (len(rows), limit))
' "$LIMIT"
