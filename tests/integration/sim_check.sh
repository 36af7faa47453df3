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
#    substeps than the dynamics take, an arm too light for its rod, whose
#    inertia about its centre of mass Box2D would lose: status 2, not its
#    abort).  The config file's limits (--help): 65536 bytes (a file of
#    65536 accepted, 65537 and /dev/zero, under a 200 MB address-space
#    limit, refused naming the file and the limit), lines of 1024 bytes
#    (1024 accepted, 1025 refused at FILE:LINE naming the limit).  --help
#    to a full disk (/dev/full) is status 1 with a message.
#    The truth CSV before the bus (a run that ends there, status 1): what
#    earlier runs left beside it (t.csv, an older t.csv.part, a killed
#    run's .t.csv.part-XXXXXX) is left byte for byte, with no new file; a
#    link stays a link to the same file; /dev/null is written directly and
#    stays the device, with nothing created in /dev; /dev/full, which takes
#    no write, is status 2 naming it.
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

# bad_line NAME LINE TEXT [WHAT]: TEXT written to a file whose line LINE is
# wrong, the message "FILE:LINE: WHAT".
bad_line() {
    local name=$1 line=$2 f=$TMP/$1.ini want="$TMP/$1.ini:$2: ${4:-}"
    printf '%b' "$3" >"$f"
    out=$("$SIM" -c "$f" -i hxnosuch0 2>&1); rc=$?
    if [ $rc -eq 2 ] && grep -qF -- "$want" <<<"$out"; then
        pass "$name: status 2, '$out'"
    else
        fail "$name: status $rc (want 2), '$out' (want $want)"
    fi
}
bad_line unknown-key 4 '; comment\n[sim]\nmode = lockstep\nmdoe = realtime\n'
bad_line unknown-section 4 '[bus]\niface = vcan0\n[physics]\ngravity_mps2 = 0\n'
bad_line bad-number 6 '[sim]\nseed = 3\n\n[dynamics]\ngravity_mps2 = 9.81\ngear_ratio = ten\n'
bad_line bad-mode 2 '[sim]\nmode = fast\n'
bad_line bad-nodes 2 '[bus]\nnodes = 1,2,3,4,5,5\n'
bad_line bad-fault-key 3 '[fault1]\nnode = 2\nwhen = 100\n'
bad_line not-key-value 3 '[sim]\nseed = 1\nthis line has no equals sign\n'
# 1e-9 kg on the default 0.05 kg rod: about its centre of mass 3.3e-12 of
# the pivot's 2.5e-4 kg m^2 (sim/dyn.h), below float's resolution
bad_line arm-too-light 2 '[dynamics]\narm_mass_kg = 1e-9\n' '[dynamics] arm_mass_kg'

# at_bus NAME ARG...: the simulator with ARGs gets to the bus (status 1)
at_bus() {
    local name=$1
    shift
    out=$("$SIM" -i hxnosuch0 --no-truth "$@" 2>&1); rc=$?
    if [ $rc -eq 1 ] && grep -q 'hxnosuch0' <<<"$out"; then
        pass "$name: status 1 at the bus"
    else
        fail "$name: status $rc (want 1, at the bus), '$out'"
    fi
}
# filler FILE BYTES: a config file of exactly BYTES bytes of comment lines
filler() {
    head -c "$2" /dev/zero | tr '\0' 'x' | fold -w 1000 | sed 's/^./;/' | head -c "$2" >"$1"
    [ "$(wc -c <"$1")" -eq "$2" ] || fail "filler $1: not $2 bytes"
}
filler "$TMP/64k.ini" 65536
at_bus "config file of 65536 bytes" -c "$TMP/64k.ini"
filler "$TMP/64k1.ini" 65537
out=$("$SIM" -c "$TMP/64k1.ini" -i hxnosuch0 2>&1); rc=$?
check "config file of 65537 bytes: status 2 ($rc), names it and 65536: '$out'" \
    test $rc -eq 2 -a "$(grep -cF -e "$TMP/64k1.ini" <<<"$out")" -ge 1 -a "$(grep -c 65536 <<<"$out")" -ge 1
out=$(ulimit -v 200000; "$SIM" -c /dev/zero -i hxnosuch0 2>&1); rc=$?
check "config file /dev/zero: status 2 ($rc), names it and 65536: '$out'" \
    test $rc -eq 2 -a "$(grep -c '/dev/zero.*65536' <<<"$out")" -ge 1
printf '[sim]\n;%s\nseed = 2\n' "$(head -c 1023 /dev/zero | tr '\0' x)" >"$TMP/line1024.ini"
at_bus "line of 1024 bytes" -c "$TMP/line1024.ini"
printf '[sim]\n;%s\nseed = 2\n' "$(head -c 1024 /dev/zero | tr '\0' x)" >"$TMP/line1025.ini"
out=$("$SIM" -c "$TMP/line1025.ini" -i hxnosuch0 2>&1); rc=$?
check "line of 1025 bytes: status 2 ($rc), at its line, names 1024: '$out'" \
    test $rc -eq 2 -a "$(grep -cF "$TMP/line1025.ini:2: " <<<"$out")" -ge 1 -a "$(grep -c 1024 <<<"$out")" -ge 1
if [ -c /dev/full ]; then
    "$SIM" --help >/dev/full 2>"$TMP/help.err"; rc=$?
    check "--help >/dev/full: status 1 ($rc), a message: '$(cat "$TMP/help.err")'" \
        test $rc -eq 1 -a -s "$TMP/help.err"
    out=$("$SIM" -i hxnosuch0 --no-truth --truth-csv /dev/full 2>&1); rc=$?
    check "--truth-csv /dev/full: status 2 ($rc), names it: '$out'" \
        test $rc -eq 2 -a "$(grep -c /dev/full <<<"$out")" -ge 1 -a -c /dev/full
else
    fail "no /dev/full"
fi

# The truth CSV's neighbours: copies to compare with, beside the directory.
D=$TMP/csv
mkdir "$D" "$TMP/orig"
printf 'old rows\n' >"$D/t.csv"
printf "an older hexa-sim's rows\n" >"$D/t.csv.part"
printf "a killed run's rows\n" >"$D/.t.csv.part-Ab12Cd"
cp -a "$D/." "$TMP/orig/"
at_bus "truth CSV beside earlier runs' files" --truth-csv "$D/t.csv"
check "truth CSV: earlier runs' files byte for byte, nothing new" \
    diff -r "$TMP/orig" "$D"
ln -s t.csv "$D/link.csv"
at_bus "truth CSV through a link" --truth-csv "$D/link.csv"
check "truth CSV: the link still a link to t.csv, t.csv as it was" \
    test -L "$D/link.csv" -a "$(readlink "$D/link.csv")" = t.csv -a "$(cat "$D/t.csv")" = 'old rows'
ls -A /dev >"$TMP/dev.before"
at_bus "truth CSV /dev/null" --truth-csv /dev/null
ls -A /dev >"$TMP/dev.after"
check "truth CSV /dev/null: still a character device, nothing new in /dev" \
    test -c /dev/null -a "$(comm -13 "$TMP/dev.before" "$TMP/dev.after" | grep -c null)" -eq 0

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
