#!/usr/bin/env bash
# hybrid_check: the vision outer loop closed end to end on vcan0.  hexa-sim
# (lockstep, ground truth in shared memory and in a CSV) and hexa-ctl with
# the simulated cameras, calibrated from rendered images only by
# tools/demo-calib (run on the host beforehand: CALIB_DIR).
#
#   tools/with-vcan -- tests/integration/hybrid_check.sh BUILD_DIR [IFACE]
#   (CALIB_DIR=DIR: calib.yaml and vision.ini from tools/demo-calib)
#
# The plate goes point to point to TARGET three times, PID only, hybrid with
# the rigid fit and hybrid with the paper's BFO; at the last cycle of the run
# phase the TRUE plate pose (the simulator's truth CSV row of that cycle,
# which hexa-ctl never sees) is compared with the target:
#  - PID only leaves the error the encoders cannot see (gravity sag through
#    the gearbox compliance and backlash: measured 0.29-0.36 mm, mostly z);
#  - hybrid-rigid must end within POS_TOL_MM / ANG_TOL_DEG of the target and
#    below half the PID-only error;
#  - hybrid-bfo: the paper's J constrains only the markers' shape, and the
#    BFO's ±2 px search lands anywhere that shape holds (docs/adjustment.md),
#    so with a good calibration its x_c is further from the truth than the
#    raw triangulation (measured 1.6 mm against 0.04 mm rigid) and the loop
#    follows it off the target; asserted as such: its worst x_c error above
#    the rigid fit's, and the run still ends without a fault;
#  - every measurement's x_c is compared with the truth at the cycle the
#    images were taken (vision log `cycle`): within MEAS_TOL_MM.
# Then a camera that cannot be opened: the run goes on PID-only, exit 0, the
# failure counted ("targets without a camera").
# Last line "hybrid: N passed, M failed".
set -uo pipefail
cd "$(dirname "$0")/../.."
. tests/support/check.sh
B=${1:?usage: tests/integration/hybrid_check.sh BUILD_DIR [IFACE]}
IFACE=${2:-${VCAN_IFACE:-vcan0}}
CALIB_DIR=${CALIB_DIR:?CALIB_DIR must name a tools/demo-calib output folder}
SIM=$B/sim/hexa-sim
CTL=$B/apps/hexa-ctl
TARGET=0,0,250,0,3,0
POS_TOL_MM=0.15
ANG_TOL_DEG=0.1
MEAS_TOL_MM=0.1
TRUTH=/hx-hybrid-check-$$
TMP=$(mktemp -d)
SIM_PID=
cleanup() { [ -n "$SIM_PID" ] && kill "$SIM_PID" 2>/dev/null; rm -rf "$TMP"; }
trap cleanup EXIT
need hybrid "$SIM" "$CTL" "$PY"

for f in "$CALIB_DIR/calib.yaml" "$CALIB_DIR/vision.ini"; do
    [ -r "$f" ] || { fail "no $f (run tools/demo-calib --out CALIB_DIR)"; summary hybrid; exit 1; }
done

# The shipped settings plus: lockstep pacing, heartbeats every 20 simulated
# ms and the stop's timeout (ctl_check.sh explains all three), a heartbeat
# consumer time for the guest's clock, a measurement timeout for it too
# (the 5 s shipped is wall time; an emulated guest on a loaded machine once
# took longer for one stereo pair, and the target went PID-only: this check
# is about accuracy, tools/demo waits 120 s likewise), the calibration, and
# the simulator's truth object as the camera.
CFG=$TMP/ctl.ini
{ cat apps/hexa-ctl.ini
  printf '\n[loop]\ntpdo_wait_ms = 1000\nstop_timeout_ms = 2000\n[bus]\nheartbeat_ms = 20\nheartbeat_timeout_ms = 3000\n'
  printf '[outer]\ntimeout_ms = 60000\n'
  printf '[vision]\ncalib = %s\nconfig = %s\nleft = %s\nright = %s\n' \
      "$CALIB_DIR/calib.yaml" "$CALIB_DIR/vision.ini" "$TRUTH" "$TRUTH"; } >"$CFG"

# run NAME CONTROL [INI-LINES]: a fresh simulator, one p2p; status in $rc
run() {
    local name=$1 control=$2 cfg=$CFG
    if [ $# -ge 3 ]; then cfg=$TMP/$name.ini; { cat "$CFG"; printf '%b' "$3"; } >"$cfg"; fi
    coproc SIMP { exec "$SIM" -i "$IFACE" --mode lockstep --step-us 1000 --steps-per-sync 2 \
        --truth "$TRUTH" --truth-csv "$TMP/$name.truth.csv" 2>"$TMP/$name.sim.err"; }
    SIM_PID=$SIMP_PID
    local line=
    read -r -t 60 line <&"${SIMP[0]}"
    if [[ $line != *ready* ]]; then
        rc=99; fail "$name: simulator not ready: $(cat "$TMP/$name.sim.err")"
    else
        "$CTL" -c "$cfg" -i "$IFACE" --control "$control" --trajectory p2p --target "$TARGET" \
            --duration 1 --settle 0.5 --log "$TMP/$name.csv" --vision-log "$TMP/$name.vision.csv" \
            2>"$TMP/$name.err"
        rc=$?
    fi
    kill "$SIM_PID" 2>/dev/null; wait "$SIM_PID" 2>/dev/null; SIM_PID=
    grep -E 'FAULT|vision:|exit' "$TMP/$name.err"
}

# final NAME: "POS_MM ANG_DEG" of the true plate against the target at the
# last run cycle, and the worst |x_c - truth| of the measurements
final() {
    "$PY" - "$TMP/$1.csv" "$TMP/$1.truth.csv" "$TMP/$1.vision.csv" <<'PY'
import csv, math, sys
ctl = [r for r in csv.DictReader(open(sys.argv[1])) if r["phase"] == "run"]
truth = {int(r["sync"]): r for r in csv.DictReader(open(sys.argv[2]))}
last = ctl[-1]
t = truth[int(last["cycle"])]
d = [float(t[k]) - float(last[c]) for k, c in (("x_mm", "xd_mm"), ("y_mm", "yd_mm"), ("z_mm", "zd_mm"))]
a = [abs(float(t[k]) - float(last[c])) for k, c in (("alpha_deg", "ad_deg"), ("beta_deg", "bd_deg"), ("gamma_deg", "gd_deg"))]
worst = 0.0
for m in csv.DictReader(open(sys.argv[3])):
    if m["status"] != "ok":
        continue
    tm = truth[int(m["cycle"])]
    e = math.dist([float(m[k]) for k in ("x_mm", "y_mm", "z_mm")], [float(tm[k]) for k in ("x_mm", "y_mm", "z_mm")])
    worst = max(worst, e)
print("%.4f %.4f %.4f" % (math.hypot(*d), max(a), worst))
PY
}

run pid pid
check "pid: exit 0 (status $rc)" [ "$rc" -eq 0 ]
read -r pid_mm pid_deg _ <<<"$(final pid)"
echo "pid only: true plate error ${pid_mm} mm, ${pid_deg} deg"

run rigid hybrid-rigid
check "hybrid-rigid: exit 0 (status $rc)" [ "$rc" -eq 0 ]
read -r rig_mm rig_deg rig_meas <<<"$(final rigid)"
n_meas=$(($(wc -l <"$TMP/rigid.vision.csv") - 1))
check "hybrid-rigid: $n_meas measurements taken" [ "$n_meas" -ge 1 ]
holds "hybrid-rigid: true error ${rig_mm} mm <= $POS_TOL_MM" 'e <= t' e="$rig_mm" t="$POS_TOL_MM"
holds "hybrid-rigid: true angle error ${rig_deg} deg <= $ANG_TOL_DEG" 'e <= t' e="$rig_deg" t="$ANG_TOL_DEG"
holds "hybrid-rigid ${rig_mm} mm below half of pid-only ${pid_mm} mm" 'h < 0.5 * p' h="$rig_mm" p="$pid_mm"
holds "hybrid-rigid: every x_c within $MEAS_TOL_MM mm of the truth when taken (worst $rig_meas)" 'e <= t' e="$rig_meas" t="$MEAS_TOL_MM"

run bfo hybrid-bfo
check "hybrid-bfo: exit 0 (status $rc)" [ "$rc" -eq 0 ]
read -r bfo_mm bfo_deg bfo_meas <<<"$(final bfo)"
echo "hybrid-bfo: true plate error ${bfo_mm} mm, ${bfo_deg} deg (pid only ${pid_mm} mm)"
holds "hybrid-bfo: worst x_c error ${bfo_meas} mm above the rigid fit's ${rig_meas} mm" 'b > r' b="$bfo_meas" r="$rig_meas"
# ... but within what the ±2 px search can do: at the plate's depth (the
# cameras 700 mm up, the plate at z 250: Z = 450 mm, disparity 700 px x
# 120 mm / 450 mm = 187 px) moving u_l and u_r 2 px apart shifts a marker's
# depth by 450 x 4 / 187 = 9.6 mm, laterally 2 px x 450 / 700 = 1.3 mm; the
# pose's tilt from such shifts moves the plate centre by a few mm more.
# 20 mm is that with margin and 12 times the 1.6 mm measured: a BFO that
# leaves its bounds or returns garbage fails it.
holds "hybrid-bfo: worst x_c error ${bfo_meas} mm below 20 mm" 'b < 20' b="$bfo_meas"

run nocam hybrid-rigid '[vision]\nleft = /hx-no-such-truth\nright = /hx-no-such-truth\n'
check "no camera: exit 0 (status $rc)" [ "$rc" -eq 0 ]
check "no camera: said PID-only" grep -q 'no vision, every target PID-only' "$TMP/nocam.err"
check "no camera: counted" grep -q ' 1 targets without a camera' "$TMP/nocam.err"
summary hybrid
