#!/usr/bin/env bash
# truth_csv_check: hexa-sim --truth-csv against what the drives report on the
# bus.
#
#   tools/with-vcan -- tests/integration/truth_csv_check.sh BUILD_DIR [IFACE]
#
# 1. --help documents --truth-csv; a CSV that cannot be created is exit
#    status 2 naming the file, with nothing left behind.
# 2. Lockstep (1 ms physics steps, 2 per SYNC): candump records
#    (tests/support/candump.sh) the six TPDO1s (0x181..0x186: statusword,
#    0x6064, 0x6077) while cansend starts the drives (NMT) and cangen sends
#    60 SYNCs (0x080, DLC 0); an SDO read (hx-co) then makes sure every SYNC
#    was handled before SIGTERM.  The drives stay in Switch on disabled (no
#    torque), so the arms fall under gravity and the encoders move every
#    SYNC.  The CSV has its header and one row per SYNC sent, sync 0..59,
#    sim_t_s = 2 ms x sync, no FILE.part left; row 0 is the rest pose the
#    simulator starts in (home: 0,0,220 mm, level); on every row and arm the
#    TPDO of that SYNC (the k-th TPDO1 of each node answers SYNC k) holds
#    exactly the count of the row's motor angle, floor(motor_deg / 360 x
#    163840) (to 1e-4 count, for the 7 printed decimals); the true arm angle
#    is within the gearbox backlash (15 arcmin total, 0.25 deg) of the
#    TPDO's; and the same comparison shifted by one SYNC fails on most rows
#    (the arms really moved: the alignment is tested, not assumed).
# 3. Realtime: one row per SYNC received (sync 0..N-1, sim_t_s never going
#    back).  Rows and TPDOs are not compared there: two SYNCs read in one
#    step get one TPDO (CiA 301), so the k-th TPDO need not answer SYNC k.
# Last line "truth-csv: N passed, M failed"; status 1 on any failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:?usage: tests/integration/truth_csv_check.sh BUILD_DIR [IFACE]}
IFACE=${2:-${VCAN_IFACE:-vcan0}}
SIM=$B/sim/hexa-sim
SYNCS=60
. tests/support/check.sh
. tests/support/candump.sh
TMP=$(mktemp -d)
SIM_PID=
cleanup() { [ -n "$SIM_PID" ] && kill "$SIM_PID" 2>/dev/null; candump_stop; rm -rf "$TMP"; }
trap cleanup EXIT

need truth-csv "$SIM" candump cansend cangen "$PY"

# ---- 1. usage -----------------------------------------------------------------
out=$("$SIM" --help 2>&1); rc=$?
check "--help documents --truth-csv and its columns" \
    test $rc -eq 0 -a "$(grep -c -e '--truth-csv' -e 'motor1_deg..motor6_deg,pose_valid' <<<"$out")" -ge 2
out=$("$SIM" -i "$IFACE" --truth-csv "$TMP/no-such-dir/t.csv" 2>&1); rc=$?
check "uncreatable CSV: status 2 ($rc), names the file: '$out'" \
    test $rc -eq 2 -a "$(grep -c "$TMP/no-such-dir/t.csv" <<<"$out")" -ge 1 -a ! -e "$TMP/no-such-dir"

# run MODE CSV: the simulator in MODE writing CSV, candump recording to
# CSV.log, NMT start by cansend and $SYNCS SYNCs by cangen (5 ms apart), then
# an SDO read of node 1
# (answered once every SYNC before it has been handled: the simulator takes
# frames in order), SIGTERM.  0 when all went.
run() {
    local mode=$1 csv=$2 line=
    coproc SIMP { exec "$SIM" -i "$IFACE" --mode "$mode" --step-us 1000 --steps-per-sync 2 \
                       --no-truth --truth-csv "$csv" 2>"$TMP/sim.err"; }
    SIM_PID=$SIMP_PID
    read -r line <&"${SIMP[0]}"
    if ! grep -q 'ready' <<<"$line"; then fail "$mode: simulator not ready: $(cat "$TMP/sim.err")"; return 1; fi
    candump_start "$csv.log" "$IFACE" || { fail "$mode: candump never showed its marker frame"; return 1; }
    cansend "$IFACE" 000#0100 || { fail "$mode: cansend NMT start"; return 1; }
    cangen "$IFACE" -I 080 -L 0 -n "$SYNCS" -g 5 || { fail "$mode: cangen SYNCs"; return 1; }
    "$B/tools/hx-co" -q -i "$IFACE" -t 5000 read 1 0x1000 0 u32 >/dev/null ||
        { fail "$mode: no SDO answer from node 1 after the SYNCs"; return 1; }
    kill -TERM "$SIM_PID"; wait "$SIM_PID"; local src=$?
    SIM_PID=
    candump_stop
    local parts=("$(dirname "$csv")/.$(basename "$csv").part-"*)
    check "$mode: SIGTERM: simulator status 0 ($src), $csv written, no temporary left" \
        test $src -eq 0 -a -s "$csv" -a ! -e "${parts[0]}"
}

# ---- 2. and 3.: run both, then compare (one Python: it starts slowly in the guest)
cat >"$TMP/cmp.py" <<'PY'
import csv, sys
CPR, BACKLASH_DEG, STEP_S = 163840, 0.25, 0.002
HEAD = ["sync", "sim_t_s", "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"] + \
       ["arm%d_deg" % i for i in range(1, 7)] + ["motor%d_deg" % i for i in range(1, 7)] + ["pose_valid"]

def say(ok, what):
    print(("PASS " if ok else "FAIL ") + what)

def count_err(row, pos, i):
    """Distance, counts, of the row's motor angle from [pos, pos + 1)."""
    x = row[14 + i] / 360.0 * CPR
    return max(pos - x, x - (pos + 1), 0.0)

def tpdos(log):
    """{(node, k): 0x6064 of the k-th TPDO1 of node} from a candump -L log."""
    tp, seen = {}, {}
    for line in open(log):   # "(time) IFACE 181#SSSSPPPPPPPPTTTT"
        cid, _, data = line.split()[2].partition("#")
        node = int(cid, 16) - 0x180
        if 1 <= node <= 6 and len(data) == 16:
            k = seen.get(node, 0)
            seen[node] = k + 1
            tp[(node, k)] = int.from_bytes(bytes.fromhex(data[4:12]), "little", signed=True)
    return tp, seen

def compare(path, n, mode):
    with open(path) as f:
        r = csv.reader(f)
        h = next(r)
        rows = [[float(x) for x in row] for row in r]
    say(h == HEAD, "%s: header %s" % (mode, ",".join(h)))
    say(len(rows) == n and [int(x[0]) for x in rows] == list(range(n)),
        "%s: %d rows (want %d), sync 0..%d" % (mode, len(rows), n, n - 1))
    valid = sum(1 for x in rows if x[-1] == 1)
    say(all(x[-1] in (0, 1) for x in rows), "%s: pose_valid 0/1 (%d of %d valid)" % (mode, valid, len(rows)))
    if mode == "realtime":
        t = [x[1] for x in rows]
        say(all(b >= a for a, b in zip(t, t[1:])), "realtime: sim_t_s never goes back (%.3f .. %.3f s)" % (t[0], t[-1]))
        return
    if len(rows) != n:
        return
    say(all(abs(x[1] - STEP_S * k) < 1e-9 for k, x in enumerate(rows)),
        "lockstep: sim_t_s = %g s x sync on every row" % STEP_S)
    r0 = rows[0]
    say(abs(r0[2]) < 1e-3 and abs(r0[3]) < 1e-3 and abs(r0[4] - 220) < 1e-3 and max(abs(a) for a in r0[5:8]) < 1e-3
        and r0[-1] == 1, "lockstep: row 0 is the rest pose at home: (%.4f, %.4f, %.4f) mm, (%.4f, %.4f, %.4f) deg"
        % tuple(r0[2:8]))
    tp, seen = tpdos(path + ".log")
    if not all(seen.get(i, 0) >= n for i in range(1, 7)):
        say(False, "lockstep: TPDO1s per node in the candump log %s, want %d each" % (seen, n))
        return
    worst = max(count_err(rows[k], tp[(i + 1, k)], i) for k in range(n) for i in range(6))
    exact = sum(1 for k in range(n) for i in range(6) if count_err(rows[k], tp[(i + 1, k)], i) <= 1e-4)
    say(exact == 6 * n, "lockstep: TPDO 0x6064 of SYNC k = floor(motor_deg_k / 360 x %d) on %d of %d (row, arm); "
        "worst %.5f counts outside" % (CPR, exact, 6 * n, worst))
    arm = max(abs(rows[k][8 + i] - tp[(i + 1, k)] * 360.0 / CPR) for k in range(n) for i in range(6))
    say(arm <= BACKLASH_DEG, "lockstep: |arm_deg - TPDO angle| <= %.2f deg (backlash): worst %.4f deg"
        % (BACKLASH_DEG, arm))
    moved = max(abs(rows[-1][14 + i] - rows[0][14 + i]) for i in range(6))
    shifted = sum(1 for k in range(n - 1) if any(count_err(rows[k], tp[(i + 1, k + 1)], i) > 1e-4 for i in range(6)))
    say(shifted > (n - 1) // 2, "lockstep: the arms fell %.3f deg; row k against the TPDO of SYNC k+1 disagrees on "
        "%d of %d rows" % (moved, shifted, n - 1))

n = int(sys.argv[1])
for path, mode in zip(sys.argv[2::2], sys.argv[3::2]):
    compare(path, n, mode)
PY
runs=()
run lockstep "$TMP/lock.csv" && runs+=("$TMP/lock.csv" lockstep)
run realtime "$TMP/rt.csv" && runs+=("$TMP/rt.csv" realtime)
if [ ${#runs[@]} -gt 0 ]; then
    out=$("$PY" "$TMP/cmp.py" "$SYNCS" "${runs[@]}" 2>&1)
    printf '%s\n' "$out"
    passed=$((passed + $(grep -c '^PASS' <<<"$out"))); failed=$((failed + $(grep -c '^FAIL' <<<"$out")))
    grep -q '^FAIL\|^PASS' <<<"$out" && ! grep -q Traceback <<<"$out" || fail "comparison: $out"
fi

summary truth-csv
