# peers_common.sh -- sourced (not run) by the bench scripts that put tumbler beside its peers
# (LIGGGHTS 3.8, LAMMPS): bench/liggghts_crosscheck.sh, bench/drift_crosscheck.sh.
#
#   source "$(dirname "${BASH_SOURCE[0]}")/peers_common.sh"
#   peers_args "$@"                            --help: the caller's header comment; --dry-run: DRY_RUN=1
#   peers_install TAG liggghts mpirun ...      missing commands (names or absolute paths) ->
#                                              bash scripts/setup.sh peers, then checked again
#   peers_find_tumbler                         TUMBLER, if unset: build/release/app/tumbler, else
#                                              the first build/*/app/tumbler (may stay empty)
#   peers_require_tumbler TAG                  the same, but exit 2 when there is none
#   peers_table1_material                      prints the scenes' [material] block (Table I:
#                                              density, friction, restitution; t_c = 1e-4 s)
#   peers_crosscheck_sphere D WALL             prints the cross-checks' [tumbler], [particles] and
#                                              [fill] blocks: sphere of diameter D (m), wall
#                                              smooth|rough, 30 rpm, f = 30 %, d = 2 mm, and the
#                                              settling rule `export liggghts` carries over
#   peers_dry_run_exit TAG                     with --dry-run: say what was found, exit 0
#
# TAG prefixes messages ("drift crosscheck: ..."). Every failure is one line on stderr, exit 2.
# Sets PEERS_ROOT (the checkout this file is in); changes no shell options of the caller.

PEERS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DRY_RUN=${DRY_RUN:-0}

peers_args() {
  local a
  for a in "$@"; do
    case $a in
      -h|--help)
        # the caller's header: the comment lines after the shebang, up to the first other line
        awk 'NR == 1 && /^#!/ { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "$0"
        exit 0 ;;
      --dry-run) DRY_RUN=1 ;;
      *) echo "$(basename "$0"): unknown argument '$a' (--help, --dry-run; the knobs are environment variables)" >&2
         exit 2 ;;
    esac
  done
}

peers_missing() {
  local c
  for c in "$@"; do command -v "$c" >/dev/null 2>&1 || echo "$c"; done
}

peers_install() {
  local tag=$1; shift
  local missing
  missing=$(peers_missing "$@")
  [ -z "$missing" ] && return 0
  echo "$tag: installing the peers (bash scripts/setup.sh peers): missing" $missing >&2
  bash "$PEERS_ROOT/scripts/setup.sh" peers
  missing=$(peers_missing "$@")
  if [ -n "$missing" ]; then
    echo "$tag: still missing after scripts/setup.sh peers:" $missing >&2
    exit 2
  fi
}

peers_find_tumbler() {
  [ -n "${TUMBLER:-}" ] && return 0
  local t
  for t in "$PEERS_ROOT/build/release/app/tumbler" "$PEERS_ROOT"/build/*/app/tumbler; do
    if [ -x "$t" ]; then TUMBLER="$t"; return 0; fi
  done
  return 0
}

peers_require_tumbler() {
  peers_find_tumbler
  [ -x "${TUMBLER:-}" ] && return 0
  echo "$1: no tumbler binary${TUMBLER:+ at $TUMBLER} (bash scripts/setup.sh build); set TUMBLER=" >&2
  exit 2
}

peers_table1_material() {
  cat <<'EOF'
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
EOF
}

peers_crosscheck_sphere() {
  cat <<EOF
[tumbler]
shape = "sphere"
diameter = $1
wall = "$2"
rpm = 30.0
fill = 0.30
[particles]
diameter = 0.002
[fill]
packing_fraction = 0.6
settle_speed = 0.01
settle_max_time = 0.6
EOF
}

peers_dry_run_exit() {
  [ "$DRY_RUN" = 1 ] || return 0
  local c
  echo "$1: dry run: nothing simulated"
  for c in liggghts lmp mpirun; do
    echo "  $c: $(command -v "$c" 2>/dev/null || echo '(not installed)')"
  done
  echo "  tumbler: ${TUMBLER:-(none)}${TUMBLER:+ ($("$TUMBLER" --version 2>/dev/null | head -1 || true))}"
  [ -n "${W:-}" ] && echo "  work dir: $W"
  exit 0
}
