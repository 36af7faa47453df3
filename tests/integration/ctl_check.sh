#!/usr/bin/env bash
# ctl_check: the controller apps/hexa-ctl against the simulator on vcan0.
#
#   tools/with-vcan -- tests/integration/ctl_check.sh BUILD_DIR [IFACE]
#
# The simulator runs in LOCKSTEP (physics per SYNC received, 2 x 1 ms steps per
# 2 ms SYNC): the QEMU guest these checks run in emulates its CPU and cannot
# run the Box2D model in real time (about half of it, more on a loaded machine), so in realtime mode
# the plant would lag the controller's fixed step unpredictably.  In lockstep
# simulated time is exactly SYNCs x 2 ms, and hexa-ctl's tpdo_wait_ms lets the
# sim pace the loop (hexa-ctl's trajectory time is cycles x period).  Timing
# figures of such runs describe the guest, not the controller.
#
# (1. The configuration checks, which need no bus, are ctl_args_check.sh's,
#    on the host.)
# 2. Point to point: exit 0; the candump trace of the run decodes with the DBC
#    and its PDOs are the positions and torques the CSV logged
#    (trace_vs_log.py); from the CSV, at the end of the settle time every
#    joint is within TOL_DEG of its reference theta_r (hexa-ctl's
#    hx_kin_inverse of the target), the reference moved by more than 1 deg, and
#    no cycle exceeded the following-error limit.
# 3. The simulator SIGKILLs itself mid-run (--die-after-ms): hexa-ctl
#    quick-stops and exits 1 within 300 ms (three of the shipped heartbeat
#    periods; the missing TPDOs, not the heartbeat, reveal it), measured
#    on hexa-ctl's own clock from the last cycle with TPDOs (CSV t_s) to its
#    final stderr line (t=).
# 4. An EMCY fault injected on node 3 (0x2310): reported with code and text,
#    quick stop, exit 1.
# 5. The same EMCY at the first SYNC, while the drives are being enabled: a
#    failed bring-up, exit 3 (as --help says), not 1.
# 6. Heartbeats stop on node 5 (TPDOs go on): "heartbeat lost", exit 1.
# 7. SIGINT during the motion: quick stop on every drive, exit 0.
# 8. Node 4 stuck from 300 ms (its drive ignores the controlword): the run
#    ends, the disable is confirmed by every drive but node 4, which is
#    named, and the end is a fault, exit 1, not a success.
# Last line "ctl: N passed, M failed"; status 1 on any failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:?usage: tests/integration/ctl_check.sh BUILD_DIR [IFACE]}
IFACE=${2:-${VCAN_IFACE:-vcan0}}
SIM=$B/sim/hexa-sim
CTL=$B/apps/hexa-ctl
TOL_DEG=0.1
. tests/support/candump.sh
. tests/support/check.sh
TMP=$(mktemp -d)
SIM_PID=
cleanup() { [ -n "$SIM_PID" ] && kill "$SIM_PID" 2>/dev/null; candump_stop; rm -rf "$TMP"; }
trap cleanup EXIT


# ---- running against the simulator -----------------------------------------
# Test settings: the shipped file plus the lockstep pacing (see above).  The
# heartbeat consumer time is on the guest's clock while the producers run on
# simulated time, which the guest stretches 3x on an idle host and 8x on a
# slow, loaded one (a SYNC every 16.5 ms for 2 ms, seen 2026-12-23).  The
# shipped 100 ms between heartbeats then came to 825 ms of the guest's time
# on average and once passed 1000 ms, so the producers send every 20
# simulated ms (10 SYNCs, ~165 ms at 8x) and the consumer allows 1000 ms.
# hexa-ctl waits up to 1 s for a cycle's TPDOs: at 40 ms, 17 of 1507 cycles
# once went on without them (the same stretch), so that their positions in
# the trace no longer matched the log.  Only the simulator-killed check
# (CFG_KILL) keeps 40 ms, since its 300 ms bound is 3 missed cycles of it.
# The stop at the end is waited for on the guest's clock as well: the
# shipped 100 ms is 5 cycles of a stretched guest, where a drive that does
# not confirm in time makes the run a fault; 2000 ms.
ctl_cfg() {  # TPDO_WAIT_MS
    cat apps/hexa-ctl.ini
    printf '\n[bus]\nheartbeat_ms = 20\nheartbeat_timeout_ms = 1000\npdo_miss_limit = 3\n'
    printf '[loop]\ntpdo_wait_ms = %s\nstop_timeout_ms = 2000\n' "$1"
}
CFG=$TMP/ctl.ini CFG_KILL=$TMP/ctl-kill.ini
ctl_cfg 1000 >"$CFG"
ctl_cfg 40 >"$CFG_KILL"
TARGET=10,-5,200,5,0,0

start_sim() {  # extra hexa-sim options; waits for its ready line
    coproc SIMP { exec "$SIM" -i "$IFACE" --mode lockstep --step-us 1000 --steps-per-sync 2 --no-truth "$@" 2>"$TMP/sim.err"; }
    SIM_PID=$SIMP_PID
    local line=
    read -r line <&"${SIMP[0]}"
    grep -q 'ready' <<<"$line"
}
stop_sim() { [ -n "$SIM_PID" ] && { kill "$SIM_PID" 2>/dev/null; wait "$SIM_PID" 2>/dev/null; }; SIM_PID=; }

# ---- 2. point to point -------------------------------------------------------
if start_sim; then
    candump_start "$TMP/p2p.log" "$IFACE" || fail "p2p: candump never showed its marker frame"
    "$CTL" -c "$CFG" -i "$IFACE" --target $TARGET --duration 1.5 --settle 1.5 --log "$TMP/p2p.csv" 2>"$TMP/p2p.err"; rc=$?
    candump_stop
    stop_sim
    # the recorded trace, decoded with the DBC by cantools, against the CSV
    res=$("$PY" tests/integration/trace_vs_log.py tools/can/hexavis-drives.dbc \
          "$TMP/p2p.log" "$TMP/p2p.csv" 0.32 2>&1)
    printf '%s\n' "$res"
    passed=$((passed + $(grep -c '^PASS' <<<"$res"))); failed=$((failed + $(grep -c '^FAIL' <<<"$res")))
    grep -q '^trace: ' <<<"$res" || fail "trace_vs_log printed no summary: $res"
    grep -E 'FAULT|timing|exit' "$TMP/p2p.err"
    if [ $rc -eq 0 ]; then pass "p2p run: exit 0"; else fail "p2p run: exit $rc: $(tail -n1 "$TMP/p2p.err")"; fi
    res=$("$PY" - "$TMP/p2p.csv" "$TOL_DEG" 2>&1 <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
tol = float(sys.argv[2])
run = [r for r in rows if r["phase"] == "run"]
if not run:
    print("FAIL no run rows"); sys.exit()
last, first = run[-1], run[0]
for i in range(1, 7):
    ref, act = float(last[f"ref{i}_deg"]), float(last[f"act{i}_deg"])
    moved = abs(ref - float(first[f"ref{i}_deg"]))
    worst = max(abs(float(r[f"ref{i}_deg"]) - float(r[f"act{i}_deg"])) for r in run)
    verdict = "PASS" if abs(ref - act) <= tol and moved > 1.0 else "FAIL"
    print(f"{verdict} p2p joint {i}: theta_r {ref:.4f} deg, theta {act:.4f} deg, error {ref - act:+.4f} (tol {tol}), "
          f"reference moved {moved:.2f} deg, worst tracking error {worst:.3f} deg over {len(run)} cycles")
# the seq column: the sequencer's states in the order a move without a
# camera takes them, the move lasting --duration (1.5 s) of control time,
# i.e. 750 cycles at 500 Hz (the log's t_s is wall time, which the guest
# stretches)
seq = [r["seq"] for r in run]
states = [x for k, x in enumerate(seq) if k == 0 or seq[k - 1] != x]
span = 0.002 * sum(r["seq"] == "move" for r in run)
ok = states[:1] == ["move"] and set(states) <= {"move", "dwell", "hold", "done"} \
    and abs(span - 1.5) <= 0.005 and all(r["seq"] == "-" for r in rows if r["phase"] != "run")
print(f"{'PASS' if ok else 'FAIL'} p2p seq column: {' -> '.join(states)}, move {span:.3f} s (1.5 s), '-' outside the run")
PY
)
    printf '%s\n' "$res"
    # six joints and the seq column: a script that died counts as a failure
    tally "p2p accuracy" 7 "$res"
else
    fail "p2p: simulator not ready: $(cat "$TMP/sim.err")"; stop_sim
fi

# run_fault NAME CTL-CONFIG SIM-OPTIONS... : hexa-ctl against a fresh
# simulator, a 3 s move and 1 s settle (FAULT_RUN overrides the two options);
# its status in $rc, stderr in $TMP/NAME.err
run_fault() {
    local name=$1 cfg=$2; shift 2
    if ! start_sim "$@"; then rc=-1; stop_sim; return; fi
    # shellcheck disable=SC2086 # FAULT_RUN is two options
    "$CTL" -c "$cfg" -i "$IFACE" --target $TARGET ${FAULT_RUN:---duration 3 --settle 1} --log "$TMP/$name.csv" 2>"$TMP/$name.err"; rc=$?
    stop_sim
    grep -E 'FAULT|quick stop|stopped|exit' "$TMP/$name.err" | head -8
}

# ---- 3. simulator killed -----------------------------------------------------
run_fault kill "$CFG_KILL" --die-after-ms 1000
lat=$("$PY" - "$TMP/kill.csv" "$TMP/kill.err" <<'PY'
import csv, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
alive = [float(r["t_s"]) for r in rows if int(r["tpdos"]) > 0]
m = re.findall(r"t=([0-9.]+) s: stopped on a fault", open(sys.argv[2]).read())
print(f"{(float(m[-1]) - alive[-1]) * 1000:.1f}" if m and alive else "none")
PY
)
if [ $rc -eq 1 ] && grep -q 'quick stop on every drive' "$TMP/kill.err" && [ "$lat" != none ] &&
   (( ${lat/./} <= 3000 )); then  # tenths of a ms: lat has one decimal
    pass "simulator killed: quick stop, exit 1, $lat ms from the last TPDOs to the exit (<= 300 ms = 3 shipped heartbeat periods)"
else
    fail "simulator killed: exit $rc, latency $lat ms: $(grep FAULT "$TMP/kill.err" | head -1)"
fi

# ---- 4. EMCY -------------------------------------------------------------------
run_fault emcy "$CFG" --fault 3:emcy@600:0x2310
if [ $rc -eq 1 ] && grep -q 'node 3 (arm 3): EMCY 0x2310 continuous over-current' "$TMP/emcy.err" &&
   grep -q 'quick stop on every drive' "$TMP/emcy.err"; then
    pass "EMCY 0x2310 on node 3 reported, quick stop, exit 1"
else
    fail "EMCY on node 3: exit $rc: $(grep -E 'FAULT|EMCY' "$TMP/emcy.err" | head -2)"
fi

# ---- 5. a fault while enabling ---------------------------------------------------
# In lockstep simulated time starts with the first SYNC: at 1 ms the drives
# are still in Switch on disabled or Ready to switch on (each transition
# takes a SYNC, three of them to Operation enabled).
run_fault emcy-enable "$CFG" --fault 3:emcy@1:0x2310
if [ $rc -eq 3 ] && grep -q 'node 3 (arm 3): EMCY 0x2310' "$TMP/emcy-enable.err" &&
   grep -q 'stopped on a fault before all six drives were enabled' "$TMP/emcy-enable.err"; then
    pass "EMCY on node 3 while enabling: bring-up failed, exit 3"
else
    fail "EMCY on node 3 while enabling: exit $rc (want 3): $(grep -E 'FAULT|stopped' "$TMP/emcy-enable.err" | head -2)"
fi

# ---- 6. heartbeat lost ---------------------------------------------------------
run_fault hb "$CFG" --fault 5:no-heartbeat@600
if [ $rc -eq 1 ] && grep -q 'node 5 (arm 5): heartbeat lost' "$TMP/hb.err"; then
    pass "no heartbeat from node 5: reported, exit 1"
else
    fail "no heartbeat from node 5: exit $rc: $(grep FAULT "$TMP/hb.err" | head -1)"
fi

# ---- 7. SIGINT -----------------------------------------------------------------
# The motion lasts 20 s of simulated time; the signal goes as soon as hexa-ctl
# says the drives are enabled and the motion began (its stderr read line by
# line), so it lands in the motion whatever the guest's speed.
if start_sim; then
    # a FIFO, not a second coproc: bash runs one coproc at a time (the
    # simulator's)
    mkfifo "$TMP/int.fifo"
    "$CTL" -c "$CFG" -i "$IFACE" --target $TARGET --duration 20 --log "$TMP/int.csv" >"$TMP/int.fifo" 2>&1 &
    ctl_pid=$!
    exec {ctl_fd}<"$TMP/int.fifo"
    : >"$TMP/int.err"
    while IFS= read -r -t 120 -u "$ctl_fd" line; do
        printf '%s\n' "$line" >>"$TMP/int.err"
        case $line in *"Operation enabled; "*) kill -INT "$ctl_pid"; break ;; esac
    done
    cat <&"$ctl_fd" >>"$TMP/int.err"
    exec {ctl_fd}<&-
    wait "$ctl_pid"; rc=$?
    stop_sim
    grep -E 'SIGINT|exit' "$TMP/int.err"
    if [ $rc -eq 0 ] && grep -q 'Operation enabled; pid, p2p' "$TMP/int.err" &&
       grep -q 'SIGINT: quick stop on every drive' "$TMP/int.err" &&
       [ "$(grep -cE 'arm [1-6]\): (Quick stop active|Switch on disabled)' "$TMP/int.err")" -eq 6 ]; then
        pass "SIGINT during the motion: six drives quick-stopped, exit 0"
    else
        fail "SIGINT: exit $rc: $(tail -n3 "$TMP/int.err")"
    fi
else
    fail "SIGINT: simulator not ready"; stop_sim
fi

# ---- 8. a drive that does not take the stop ------------------------------------
# a short run: the whole of it goes through, to the stop at its end
FAULT_RUN="--duration 0.5 --settle 0.2" run_fault stuck "$CFG" --fault 4:stuck@300
others=$(grep -cE '^hexa-ctl: node [12356] \(arm [12356]\): Switched on$' "$TMP/stuck.err")
if [ $rc -eq 1 ] && [ "$others" -eq 5 ] &&
   grep -q 'done: disabling operation on every drive' "$TMP/stuck.err" &&
   grep -qx 'hexa-ctl: node 4 (arm 4): Operation enabled, stop not confirmed' "$TMP/stuck.err" &&
   grep -q 'FAULT: not every drive confirmed the stop within' "$TMP/stuck.err"; then
    pass "node 4 stuck: the other five disabled, node 4 named as not confirming, exit 1"
else
    fail "node 4 stuck: exit $rc (want 1), $others of 5 others Switched on: $(grep -E 'node 4|FAULT|exit' "$TMP/stuck.err" | head -3)"
fi

summary ctl
