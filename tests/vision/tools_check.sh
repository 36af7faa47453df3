#!/usr/bin/env bash
# tools_check: how the host tools around the vision path fail, end to end
# and without a CAN bus: hx-workspace, hx-render, tools/can/gen-dbc and
# tools/demo-calib (also from a checkout whose path has a space in it).
# Each refuses a malformed command line with a usage error (exit 2) naming
# the option, before it writes anything: an empty file or folder name, a
# --set key or value hx-workspace does not take, two hx-render outputs that
# name one file (by the same name, through a link, "..", or the --out
# folder), a number not in plain decimal.  Each writes its outputs under
# temporary names and renames them only when complete, so that a write that
# fails (a full disk, here a file size limit with SIGXFSZ ignored, so that
# writes fail with EFBIG as on a full file system; or a standard output on
# /dev/full or closed, for hx-workspace's summary, which then exits 1) exits non-zero with a message and leaves the old files
# as they were and no temporary behind.  hx-workspace creates a missing
# --out folder with its parents (as mkdir -p), and runs gnuplot without a
# shell, so an --out name is never interpreted.  Last line "tools: N
# passed, M failed".
#
#   tests/vision/tools_check.sh [BUILD_DIR]      (default build/release)
set -uo pipefail
cd "$(dirname "$0")/../.." || exit 1
ROOT=$PWD
B=${1:-build/release}
WS=$B/tools/hx-workspace
. tests/support/check.sh
need tools "$WS" "$B/tools/hx-render" "$B/tools/hx-calib" "$B/tools/hx-co" "$B/apps/hx-pose" \
    "$B/apps/hexa-ctl" "$B/sim/hexa-sim" python3 gnuplot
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
export -f is_png
# snap DIR: a copy of DIR as it is now; unchanged DIR: DIR byte for byte as
# snap saw it, no file more or less, links left links
snap() { rm -rf "$1.snap"; cp -a "$1" "$1.snap"; }
unchanged() { diff -r --no-dereference "$1.snap" "$1" >/dev/null; }
export -f unchanged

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
# The summary that cannot be delivered fails the run: the old files, the PNG
# too, must then be as they were.
for how in full closed; do
    seed "$TMP/ws-$how" "${WSF[@]}" workspace.png
    snap "$TMP/ws-$how"
    if [ $how = full ]; then
        "$WS" --step 10 --out "$TMP/ws-$how" >/dev/full 2>"$TMP/ws-$how.err"; rc=$?
    else
        "$WS" --step 10 --out "$TMP/ws-$how" >&- 2>"$TMP/ws-$how.err"; rc=$?
    fi
    check "hx-workspace, standard output $how: exit 1 ($rc), the old data, script and PNG untouched: $(cat "$TMP/ws-$how.err")" \
        bash -c '[ $1 -eq 1 ] && unchanged "$2"' _ $rc "$TMP/ws-$how"
done
# Every program's --help whose text is not delivered (a full disk, a closed
# standard output): exit 1 and one line naming the program and the reason,
# as Python's os.strerror words it.
no_space=$(python3 -c 'import errno, os; print(os.strerror(errno.ENOSPC))')
bad_fd=$(python3 -c 'import errno, os; print(os.strerror(errno.EBADF))')
for tool in apps/hexa-ctl apps/hx-pose sim/hexa-sim tools/hx-calib tools/hx-render tools/hx-workspace \
            tools/hx-co; do
    name=${tool##*/}
    "$B/$tool" --help >/dev/full 2>"$TMP/help.err"; rc=$?
    check "$name --help > /dev/full: exit 1 ($rc), one line naming the reason: $(cat "$TMP/help.err")" \
        test $rc -eq 1 -a "$(cat "$TMP/help.err")" = "$name: standard output: cannot write the help: $no_space"
    "$B/$tool" --help >&- 2>"$TMP/help.err"; rc=$?
    check "$name --help, standard output closed: exit 1 ($rc), one line naming the reason: $(cat "$TMP/help.err")" \
        test $rc -eq 1 -a "$(cat "$TMP/help.err")" = "$name: standard output: cannot write the help: $bad_fd"
done

# --set: the key at fault named, and exit 2 for a key or value it does not
# take (1: a robot that cannot reach its home pose); nothing created.
for spec in "arm_mm=-100|2|arm_mm" "arm_mm=nan|2|arm_mm|value" "bogus=1|2|bogus|unknown" \
            "arm_mm|2|arm_mm" "base_radius_mm=20|2|base_radius_mm" "rod_mm=10|1|rod_mm"; do
    IFS='|' read -r kv want n1 n2 <<<"$spec"
    err=$("$WS" --set "$kv" --step 10 --no-plot --out "$TMP/ws-set" 2>&1 >/dev/null); rc=$?
    check "hx-workspace --set $kv: exit $want ($rc), names '$n1'${n2:+ and says '$n2'}, nothing created: $err" \
        bash -c '[ $1 -eq $2 ] && grep -qF -e "$3" <<<"$5" && grep -qiF -e "${4:-$3}" <<<"$5" && [ ! -e "$6" ]' \
        _ $rc "$want" "$n1" "$n2" "$err" "$TMP/ws-set"
done

# --out: the missing folders above it made too, 0777 less the umask; a
# name through a file is refused and the file left as it was.
(umask 027 && exec "$WS" --step 10 --no-plot --out "$TMP/mk/a/b/c" >/dev/null 2>"$TMP/mk.err"); rc=$?
check "hx-workspace --out a/b/c, none there: exit 0 ($rc), the folders made (umask 027: 750), the files in c: $(cat "$TMP/mk.err")" \
    bash -c '[ $1 -eq 0 ] && [ "$(stat -c %a "$2/a" "$2/a/b" "$2/a/b/c" | tr "\n" " ")" = "750 750 750 " ] &&
             for f in workspace_slices.dat workspace_rays.dat workspace_traj.dat workspace.gp; do [ -s "$2/a/b/c/$f" ] || exit 1; done' _ $rc "$TMP/mk"
seed "$TMP/mkf" file
snap "$TMP/mkf"
err=$("$WS" --step 10 --no-plot --out "$TMP/mkf/file/x" 2>&1 >/dev/null); rc=$?
check "hx-workspace --out FILE/x: exit 1 ($rc), the file untouched: $err" \
    bash -c '[ $1 -eq 1 ] && unchanged "$2"' _ $rc "$TMP/mkf"

# A folder name with shell syntax in it is only a name.
mkdir -p "$TMP/inj"
name="inj'; touch INJECTED; echo '"
(cd "$TMP/inj" && "$WS" --step 10 --out "$name" >"$TMP/inj.out" 2>"$TMP/inj.err"); rc=$?
check "hx-workspace --out \"$name\": exit 0 ($rc), no INJECTED anywhere, the data, script and PNG in that folder: $(cat "$TMP/inj.err")" \
    bash -c '[ $1 -eq 0 ] && [ -z "$(find "$2" -name INJECTED)" ] && [ ! -e INJECTED ] &&
             for f in workspace_slices.dat workspace_rays.dat workspace_traj.dat workspace.gp; do [ -s "$2/inj/$3/$f" ] || exit 1; done &&
             [ "$(head -c 8 "$2/inj/$3/workspace.png" | od -An -tx1 | tr -d " \n")" = 89504e470d0a1a0a ] &&
             [ -z "$(ls -A "$2/inj/$3" | grep "^\.")" ]' _ $rc "$TMP" "$name"

# ---- hx-render ----------------------------------------------------------------
REN=$B/tools/hx-render
RF=(left.png right.png truth.json)
# An empty name is refused before anything is written: an --out of "" would
# be "/".  Under a zero file size limit, so that a tool that did write there
# fails before it leaves anything in /.
# in_root: what of hx-render's outputs and their temporaries is in /
in_root() { ls -A / | grep -E '^\.?(left\.png|right\.png|truth\.json)' || true; }
in_root >"$TMP/root.before"
mkdir -p "$TMP/re"
for opt in --out --calib --calib-true; do
    err=$(cd "$TMP/re" && limited 0 "$REN" --supersample 1 "$opt" "" 2>&1 >/dev/null); rc=$?
    check "hx-render $opt '': exit 2 ($rc), names $opt, nothing written here or in /: $err" \
        bash -c '[ $1 -eq 2 ] && grep -qF -e "$2" <<<"$3" && [ -z "$(ls -A "$4")" ] && [ "$5" = "$(cat "$6")" ]' \
        _ $rc "$opt" "$err" "$TMP/re" "$(in_root)" "$TMP/root.before"
done
err=$(cd "$TMP/re" && "$REN" --supersample 1 --from-sim= 2>&1 >/dev/null); rc=$?
check "hx-render --from-sim=: exit 2 ($rc), names --from-sim, nothing written: $err" \
    test $rc -eq 2 -a -n "$(grep -F -e "--from-sim" <<<"$err")" -a -z "$(ls -A "$TMP/re")"

# Two outputs naming one file: the later rename would lose the earlier
# output.  A usage error naming both options (--calib not as the start of
# --calib-true), every file left as it was.
seed "$TMP/rd" "${RF[@]}" c.yaml
mkdir -p "$TMP/rd/sub"
ln -s c.yaml "$TMP/rd/link.yaml"
snap "$TMP/rd"
for spec in "--out|$TMP/rd|--calib|$TMP/rd/left.png" \
            "--calib-true|$TMP/rd/c.yaml|--calib|$TMP/rd/c.yaml" \
            "--calib-true|$TMP/rd/c.yaml|--calib|$TMP/rd/link.yaml" \
            "--calib-true|$TMP/rd/c.yaml|--calib|$TMP/rd/sub/../c.yaml" \
            "--out|$TMP/rd/sub/..|--calib-true|$TMP/rd/truth.json"; do
    IFS='|' read -r o1 v1 o2 v2 <<<"$spec"
    args=("$o1" "$v1" "$o2" "$v2")
    [ "$o1" = --out ] || args+=(--out "$TMP/rd-out")
    rm -rf "$TMP/rd" "$TMP/rd-out" && cp -a "$TMP/rd.snap" "$TMP/rd" && mkdir "$TMP/rd-out"
    err=$("$REN" --supersample 1 "${args[@]}" 2>&1 >/dev/null); rc=$?
    check "hx-render $o1 ${v1#$TMP/} $o2 ${v2#$TMP/}: exit 2 ($rc), names both, every file as it was: $err" \
        bash -c '[ $1 -eq 2 ] && grep -qE -e "$2([^-a-z]|\$)" <<<"$4" && grep -qE -e "$3([^-a-z]|\$)" <<<"$4" &&
                 unchanged "$5" && [ -z "$(ls -A "$6")" ]' \
        _ $rc "$o1" "$o2" "$err" "$TMP/rd" "$TMP/rd-out"
done
# Different names in one folder are different files.
mkdir -p "$TMP/rd2"
"$REN" --supersample 1 --out "$TMP/rd2" --calib "$TMP/rd2/c.yaml" --calib-true "$TMP/rd2/t.yaml" 2>"$TMP/rd2.err"; rc=$?
check "hx-render --out D --calib D/c.yaml --calib-true D/t.yaml: exit 0 ($rc), all five written: $(cat "$TMP/rd2.err")" \
    bash -c '[ $1 -eq 0 ] && [ "$(ls -A "$2" | tr "\n" " ")" = "c.yaml left.png right.png t.yaml truth.json " ] &&
             ! cmp -s "$2/c.yaml" "$2/t.yaml" && is_png "$2/left.png" && is_png "$2/right.png"' _ $rc "$TMP/rd2"

# Whole numbers are decimal: 010 is ten and 09 nine (as the frame that
# truth.json records), 0x10 is refused; so are signs, spaces and overflow.
for spec in "010|10" "09|9"; do
    IFS='|' read -r val want <<<"$spec"
    mkdir -p "$TMP/rn-$val"
    "$REN" --supersample 1 --frame "$val" --out "$TMP/rn-$val" 2>"$TMP/rn.err"; rc=$?
    frame=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["frame"])' "$TMP/rn-$val/truth.json" 2>/dev/null)
    check "hx-render --frame $val: exit 0 ($rc), frame $want in truth.json ($frame): $(cat "$TMP/rn.err")" \
        test $rc -eq 0 -a "$frame" = "$want"
done
# Other numbers are plain decimals (hex, inf, nan, signs and blanks refused);
# a pose in them reaches truth.json as given.
mkdir -p "$TMP/rp"
"$REN" --supersample 1 --pose 5,-3.5,210,1e0,.0,-2 --out "$TMP/rp" 2>"$TMP/rp.err"; rc=$?
pose=$(python3 -c 'import json, sys; p = json.load(open(sys.argv[1]))["pose"]
print(*(p[k] for k in ("x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg")))' "$TMP/rp/truth.json" 2>/dev/null)
check "hx-render --pose 5,-3.5,210,1e0,.0,-2: exit 0 ($rc), that pose in truth.json ($pose): $(cat "$TMP/rp.err")" \
    test $rc -eq 0 -a "$pose" = "5.0 -3.5 210.0 1.0 0.0 -2.0"
for spec in "--seed|0x10" "--frame|0x10" "--calib-seed|0x10" "--seed|+7" "--seed|-1" "--seed| 7" "--seed|" \
            "--seed|18446744073709551616" "--pose|0x10,0,220,0,0,0" "--pose|0,0,220,0,0,inf" \
            "--pose|0,0,220,0,0, 5" "--pose|0,0,220,0,0,5," "--pose|0,0,220,0,0" "--noise|0x1" \
            "--marker-mm|+8" "--calib-error|0,0,0,nan" "--tag-mm|1e999"; do
    IFS='|' read -r opt val <<<"$spec"
    rm -rf "$TMP/rn-bad" && mkdir "$TMP/rn-bad"
    err=$("$REN" --supersample 1 "$opt" "$val" --out "$TMP/rn-bad" 2>&1 >/dev/null); rc=$?
    check "hx-render $opt '$val': exit 2 ($rc), names $opt, nothing written: $err" \
        test $rc -eq 2 -a -n "$(grep -F -e "$opt" <<<"$err")" -a -z "$(ls -A "$TMP/rn-bad")"
done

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
