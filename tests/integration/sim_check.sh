#!/usr/bin/env bash
# sim_check: the simulator sim/hexa-sim on a vcan interface.
#
#   tools/with-vcan -- tests/integration/sim_check.sh BUILD_DIR [IFACE]
#
# 1. Configuration: --help; sim/hexa-sim.ini (every key at its default) is
#    accepted; bad lines (unknown key, unknown section, bad value, not
#    key = value) exit with status 2 and a message naming FILE:LINE; so do
#    bad options (naming the option, a short one in a cluster too) and
#    settings that would fail only at run time (a fault code 0, a truth
#    name with two '/', a truth CSV that is a directory, a step of more
#    substeps than the dynamics take).
# 2. tests/integration/sim_check.py: an independent master (the PyPI
#    canopen package, loading sim/hexavis-drive.eds) against the running
#    simulator in realtime and lockstep mode (see that file).
# Last line "sim: N passed, M failed"; status 1 on any failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:?usage: tests/integration/sim_check.sh BUILD_DIR [IFACE]}
IFACE=${2:-${VCAN_IFACE:-vcan0}}
SIM=$B/sim/hexa-sim
. tests/support/check.sh
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

out=$("$SIM" --help 2>&1); rc=$?
if [ $rc -eq 0 ] && grep -q '^Usage: hexa-sim' <<<"$out" && grep -q -- '--steps-per-sync' <<<"$out"; then
    pass "--help"
else
    fail "--help (status $rc)"
fi

# The shipped file parses; an unknown interface then fails at the bus (1),
# not at the configuration (2).
out=$("$SIM" -c sim/hexa-sim.ini -i hxnosuch0 2>&1); rc=$?
if [ $rc -eq 1 ] && grep -q 'hxnosuch0' <<<"$out"; then
    pass "sim/hexa-sim.ini accepted (then: $out)"
else
    fail "sim/hexa-sim.ini: status $rc: $out"
fi

# bad_line NAME LINE TEXT: TEXT written to a file whose line LINE is wrong.
bad_line() {
    local name=$1 line=$2 f=$TMP/$1.ini
    printf '%b' "$3" >"$f"
    out=$("$SIM" -c "$f" -i hxnosuch0 2>&1); rc=$?
    if [ $rc -eq 2 ] && grep -q "$f:$line: " <<<"$out"; then
        pass "$name: status 2, '$out'"
    else
        fail "$name: status $rc (want 2), '$out' (want $f:$line:)"
    fi
}
bad_line unknown-key 4 '; comment\n[sim]\nmode = lockstep\nmdoe = realtime\n'
bad_line unknown-section 4 '[bus]\niface = vcan0\n[physics]\ngravity_mps2 = 0\n'
bad_line bad-number 6 '[sim]\nseed = 3\n\n[dynamics]\ngravity_mps2 = 9.81\ngear_ratio = ten\n'
bad_line bad-mode 2 '[sim]\nmode = fast\n'
bad_line bad-nodes 2 '[bus]\nnodes = 1,2,3,4,5,5\n'
bad_line bad-fault-key 3 '[fault1]\nnode = 2\nwhen = 100\n'
bad_line not-key-value 3 '[sim]\nseed = 1\nthis line has no equals sign\n'
out=$("$SIM" -c "$TMP/missing.ini" 2>&1); rc=$?
if [ $rc -eq 2 ] && grep -q "$TMP/missing.ini" <<<"$out"; then pass "missing file: status 2"; else fail "missing file: status $rc, '$out'"; fi
out=$("$SIM" --fault 9:emcy 2>&1); rc=$?
if [ $rc -eq 2 ] && grep -q 'node 9' <<<"$out"; then pass "fault on an unknown node: status 2"; else fail "fault on node 9: status $rc, '$out'"; fi

# usage_err NAME WANT ARG...: the simulator with ARGs exits with status 2
# before it opens the bus, saying WANT.
usage_err() {
    local name=$1 want=$2
    shift 2
    out=$("$SIM" -i hxnosuch0 "$@" 2>&1); rc=$?
    if [ $rc -eq 2 ] && grep -qF -- "$want" <<<"$out"; then
        pass "$name: status 2, '$out'"
    else
        fail "$name: status $rc (want 2), '$out' (want $want)"
    fi
}
usage_err unknown-short-in-cluster "unknown option '-x'" -xv
usage_err unknown-long "option '--bogus'" --bogus
usage_err missing-value "option '--nodes' needs a value" --nodes
usage_err emcy-code-0 "0 is no fault" --fault 1:emcy@0:0
usage_err abort-code-0 "0 is no fault" --fault 2:sdo-abort:0
usage_err truth-name-two-slashes "--truth '/a/b'" --truth /a/b
usage_err truth-csv-directory "--truth-csv '$TMP' is a directory" --truth-csv "$TMP"
printf '[dynamics]\nmax_substep_s = 5e-7\n' >"$TMP/substep.ini"
usage_err too-many-substeps "max_substep_s at $TMP/substep.ini:2" -c "$TMP/substep.ini" \
    --step-us 1000000

need sim "$PY"
out=$("$PY" -u tests/integration/sim_check.py --sim "$SIM" --iface "$IFACE" 2>&1); rc=$?
printf '%s\n' "$out" | grep -v '^sim: '
absorb sim_check.py "$rc" "$out"
summary sim
