#!/usr/bin/env bash
# The repository stands alone: no tracked file may read or name a folder beside the checkout
# or an absolute path of one machine. Prints each offending line; exit 2 when there is one.
#   bash scripts/check_standalone.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
patterns=("\.\./shared" "/wor[k]/" "shared/(peers|reference|paper)" "DESIGN\\.md" "/home/[a-z]" "/root/")
found=0
for p in "${patterns[@]}"; do
  if git ls-files -z -- . ':!scripts/check_standalone.sh' | xargs -0 grep -nIE -- "$p" 2>/dev/null; then found=1; fi
done
if [ "$found" = 1 ]; then
  echo "check_standalone: the lines above name something outside the repository" >&2
  exit 2
fi
echo "check_standalone: no tracked file names anything outside the repository" >&2
