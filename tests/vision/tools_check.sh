#!/usr/bin/env bash
# tools_check: how the host tools around the vision path fail, end to end
# and without a CAN bus: hx-workspace, tools/can/gen-dbc and
# tools/demo-calib (also from a checkout whose path has a space in it).  Each refuses a malformed command line with a usage
# error (exit 2) naming the option, writes its outputs under temporary names
# and renames them only when complete, so that a write that fails (a full
# disk, here a file size limit with SIGXFSZ ignored, so that writes fail
# with EFBIG as on a full file system) exits non-zero with a message and
# leaves the old files as they were and no temporary behind; and
# hx-workspace runs gnuplot without a shell, so an --out name is never
# interpreted.  Last line "tools: N passed, M failed".
#
#   tests/vision/tools_check.sh [BUILD_DIR]      (default build/release)
set -uo pipefail
cd "$(dirname "$0")/../.." || exit 1
ROOT=$PWD
B=${1:-build/release}
WS=$B/tools/hx-workspace
. tests/support/check.sh
need tools "$WS" "$B/tools/hx-render" "$B/tools/hx-calib" "$B/apps/hx-pose" python3 gnuplot
B=$(cd "$B" && pwd)
WS=$B/tools/hx-workspace
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# limited KIB CMD...: CMD with every file it writes limited to KIB KiB
limited() { (trap '' XFSZ; ulimit -f "$1"; shift; exec "$@"); }
# seed DIR NAME...: files of a known content, standing for an earlier run
seed() { local d=$1 f; shift; mkdir -p "$d"; for f in "$@"; do echo "old $f" >"$d/$f"; done; }
# kept DIR NAME...: exactly those files in DIR, each as seed wrote it
kept() {
    local d=$1 f; shift
    for f in "$@"; do [ "$(cat "$d/$f" 2>/dev/null)" = "old $f" ] || return 1; done
    [ "$(ls -A "$d" | sort | tr '\n' ' ')" = "$(printf '%s\n' "$@" | sort | tr '\n' ' ')" ]
}
is_png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]; }

# ---- hx-workspace -------------------------------------------------------------
WSF=(workspace_slices.dat workspace_rays.dat workspace_traj.dat workspace.gp)
err=$("$WS" --step 1,2,x --no-plot --out "$TMP/ws-bad" 2>&1 >/dev/null); rc=$?
check "hx-workspace --step 1,2,x: exit 2 ($rc), --step named, nothing written: $err" \
    test $rc -eq 2 -a -n "$(grep -F -e "--step '1,2,x'" <<<"$err")" -a ! -e "$TMP/ws-bad"
err=$("$WS" --step 0.05 --no-plot --out "$TMP/ws-bad" 2>&1 >/dev/null); rc=$?
check "hx-workspace --step 0.05: exit 2 ($rc), range given: $err" \
    test $rc -eq 2 -a -n "$(grep -F "[0.1, 50]" <<<"$err")"

# Every z step of 10 mm: workspace_rays.dat is 10-30 KB, the PNG over 100 KB.
seed "$TMP/ws1" "${WSF[@]}"
out=$(limited 4 "$WS" --step 10 --no-plot --out "$TMP/ws1" 2>"$TMP/ws1.err"); rc=$?
check "hx-workspace, a data file cannot be written (4 KiB limit): exit 1 ($rc), says which, old files kept, no temporaries, no 'wrote': $(cat "$TMP/ws1.err")" \
    bash -c '[ $1 -eq 1 ] && grep -q "workspace_rays.dat: write failed" "$2" && ! grep -q "^wrote" <<<"$3"' _ $rc "$TMP/ws1.err" "$out"
check "hx-workspace: the old data and script files untouched, nothing else there" kept "$TMP/ws1" "${WSF[@]}"
seed "$TMP/ws2" "${WSF[@]}"
limited 64 "$WS" --step 10 --out "$TMP/ws2" >/dev/null 2>"$TMP/ws2.err"; rc=$?
check "hx-workspace, the PNG cannot be written whole (64 KiB limit): exit 1 ($rc), no workspace.png, no temporaries: $(cat "$TMP/ws2.err")" \
    bash -c '[ $1 -eq 1 ] && [ ! -e "$2/workspace.png" ] && [ -z "$(ls -A "$2" | grep "^\.")" ] &&
             [ "$(ls "$2" | wc -l)" -eq 4 ] && ! grep -qx "old workspace.gp" "$2/workspace.gp"' _ $rc "$TMP/ws2"
"$WS" --step 10 --no-plot --out "$TMP/ws3" >/dev/full 2>"$TMP/ws3.err"; rc=$?
check "hx-workspace > /dev/full: exit 1 ($rc) and says so: $(cat "$TMP/ws3.err")" \
    bash -c '[ $1 -eq 1 ] && grep -q "standard output" "$2"' _ $rc "$TMP/ws3.err"

# A folder name with shell syntax in it is only a name.
mkdir -p "$TMP/inj"
name="inj'; touch INJECTED; echo '"
(cd "$TMP/inj" && "$WS" --step 10 --out "$name" >"$TMP/inj.out" 2>"$TMP/inj.err"); rc=$?
check "hx-workspace --out \"$name\": exit 0 ($rc), no INJECTED anywhere, the data, script and PNG in that folder: $(cat "$TMP/inj.err")" \
    bash -c '[ $1 -eq 0 ] && [ -z "$(find "$2" -name INJECTED)" ] && [ ! -e INJECTED ] &&
             for f in workspace_slices.dat workspace_rays.dat workspace_traj.dat workspace.gp; do [ -s "$2/inj/$3/$f" ] || exit 1; done &&
             [ "$(head -c 8 "$2/inj/$3/workspace.png" | od -An -tx1 | tr -d " \n")" = 89504e470d0a1a0a ] &&
             [ -z "$(ls -A "$2/inj/$3" | grep "^\.")" ]' _ $rc "$TMP" "$name"

# ---- tools/can/gen-dbc --------------------------------------------------------
GEN=$ROOT/tools/can/gen-dbc
mkdir -p "$TMP/dbc"
err=$(cd "$TMP/dbc" && "$GEN" --bogus 2>&1 >/dev/null); rc=$?
check "gen-dbc --bogus: exit 2 ($rc), the option named, no file written: $err" \
    test $rc -eq 2 -a -n "$(grep -F -e "'--bogus'" <<<"$err")" -a -z "$(ls -A "$TMP/dbc")"
err=$(cd "$TMP/dbc" && "$GEN" a.dbc b.dbc 2>&1 >/dev/null); rc=$?
check "gen-dbc with two outputs: exit 2 ($rc), no file written: $err" \
    test $rc -eq 2 -a -z "$(ls -A "$TMP/dbc")"
seed "$TMP/dbc" x.dbc
err=$(limited 4 "$GEN" "$TMP/dbc/x.dbc" 2>&1); rc=$?
check "gen-dbc, the file cannot be written (4 KiB limit): exit 1 ($rc), one line naming it, no traceback: $err" \
    test $rc -eq 1 -a "$(wc -l <<<"$err")" -eq 1 -a -n "$(grep -F "x.dbc" <<<"$err")" -a -z "$(grep -i traceback <<<"$err")"
check "gen-dbc: the old file untouched, no temporary" kept "$TMP/dbc" x.dbc
# The default output is beside the script, wherever it is run from: a copy
# of the script in a folder of its own, run from another.
mkdir -p "$TMP/gen/can" "$TMP/gen/cwd"
cp "$GEN" "$TMP/gen/can/gen-dbc"
(cd "$TMP/gen/cwd" && "$TMP/gen/can/gen-dbc"); rc=$?
"$GEN" "$TMP/gen/explicit.dbc"
check "gen-dbc without OUT: exit 0 ($rc), hexavis-drives.dbc beside the script (same as an explicit OUT), nothing in the cwd" \
    bash -c '[ $1 -eq 0 ] && [ -z "$(ls -A "$2/cwd")" ] && head -1 "$2/can/hexavis-drives.dbc" | grep -qx "VERSION \"hexavis 1\"" &&
             cmp -s "$2/can/hexavis-drives.dbc" "$2/explicit.dbc" && [ "$(ls -A "$2/can" | tr "\n" " ")" = "gen-dbc hexavis-drives.dbc " ]' _ $rc "$TMP/gen"

# ---- tools/demo-calib ---------------------------------------------------------
DCF=(calib.yaml robot.yaml vision.ini calib.txt)
# A stale temporary name of the old script, a dangling symlink, in the way;
# and the script run from a checkout whose path has a space in it.
mkdir -p "$TMP/dc1" "$TMP/check out/tools"
ln -s "$TMP/no-such-folder/x" "$TMP/dc1/.robot.yaml.tmp"
cp -r tools/demo-calib tools/demo-lib "$TMP/check out/tools/"
"$TMP/check out/tools/demo-calib" --out "$TMP/dc1" --build "$B" >"$TMP/dc1.log" 2>&1; rc=$?
check "demo-calib from '$TMP/check out', beside a dangling symlink: exit 0 ($rc), all four files written, no temporaries: $(tail -2 "$TMP/dc1.log" | tr '\n' ' ')" \
    bash -c '[ $1 -eq 0 ] && for f in calib.yaml robot.yaml vision.ini calib.txt; do [ -s "$2/$f" ] || exit 1; done &&
             [ "$(ls -A "$2" | grep "^\." | tr "\n" " ")" = ".robot.yaml.tmp " ] &&
             grep -q "^robot_from_cam_t_mm = " "$2/vision.ini" && grep -q "^t_mm:" "$2/robot.yaml"' _ $rc "$TMP/dc1"
# The final copies fail (cp limited to 1 KiB, calib.yaml is 3 KB): a cp on
# PATH that runs the real one under the limit.
mkdir -p "$TMP/bin"
printf '#!/bin/sh\ntrap "" XFSZ\nulimit -f 1\nexec %s "$@"\n' "$(command -v cp)" >"$TMP/bin/cp"
chmod +x "$TMP/bin/cp"
seed "$TMP/dc2" "${DCF[@]}"
PATH=$TMP/bin:$PATH tools/demo-calib --out "$TMP/dc2" --build "$B" >"$TMP/dc2.log" 2>&1; rc=$?
check "demo-calib, the outputs cannot be copied: exit 1 ($rc), says so: $(tail -1 "$TMP/dc2.log")" \
    bash -c '[ $1 -eq 1 ] && tail -1 "$2" | grep -q "^demo-calib: .*calib.yaml"' _ $rc "$TMP/dc2.log"
check "demo-calib: the old files untouched, no temporaries" kept "$TMP/dc2" "${DCF[@]}"

summary tools
