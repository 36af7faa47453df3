#!/usr/bin/env bash
# The DBC of the drive bus (tools/can/hexavis-drives.dbc) against frames our
# lib encodes, through can-utils and cantools.
#
#   tests/integration/dbc_trace_check.sh BUILD_DIR [IFACE] [--save FILE]
#   (inside vcan0: tools/with-vcan -- tests/integration/dbc_trace_check.sh build/release)
#
# 1. candump -L records while trace_frames (co_nmt, co_sync, co_pdo with
#    co_boot's default layout for drives 1..6, co_emcy, through the SocketCAN
#    driver) sends 50 frames; `cantools decode` of the recorded log must give,
#    frame by frame and in order, the physical values worked out by hand
#    below.  --save FILE keeps the recorded log (that is how
#    tests/integration/data/drives-trace.log was made).
# 2. The committed trace, tests/integration/data/drives-trace.log, must
#    decode to the same values.
# 3. canplayer replays the recorded log while a second candump records: the
#    replayed frames must equal the recorded ones (ids and data, in order).
# candump is synchronised without sleeping: marker frames (0x7FF) are sent
# until its output shows one, and an end marker (0x7FE) is sent after the
# traffic; everything up to it has then been recorded.  Markers are not
# kept in the logs.  Last line "dbc: N passed, M failed"; status 1 on failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:?usage: tests/integration/dbc_trace_check.sh BUILD_DIR [IFACE] [--save FILE]}
shift
IFACE=vcan0 SAVE=
while [ $# -gt 0 ]; do
    case $1 in
        --save) SAVE=${2:?--save needs a file}; shift 2 ;;
        *) IFACE=$1; shift ;;
    esac
done
. tests/support/check.sh
DBC=tools/can/hexavis-drives.dbc
COMMITTED=tests/integration/data/drives-trace.log
finish() { summary dbc; exit; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/dbc_trace.XXXXXX")
. tests/support/candump.sh
cleanup() {
    candump_stop
    rm -rf "$tmp"
}
trap cleanup EXIT

# Physical values by hand.  Positions: 360 / 163840 = 9/4096 deg per
# increment; torques: 0.1 % per thousandth; VendorData: bytes 01 02 03 04 05
# little-endian = 0x0504030201 = 21542142465.
EXPECTED='000 NMT Command=ResetCommunication NodeId=0
701 Heartbeat_Drive1 NMTState=BootUp
702 Heartbeat_Drive2 NMTState=BootUp
703 Heartbeat_Drive3 NMTState=BootUp
704 Heartbeat_Drive4 NMTState=BootUp
705 Heartbeat_Drive5 NMTState=BootUp
706 Heartbeat_Drive6 NMTState=BootUp
701 Heartbeat_Drive1 NMTState=PreOperational
702 Heartbeat_Drive2 NMTState=PreOperational
703 Heartbeat_Drive3 NMTState=PreOperational
704 Heartbeat_Drive4 NMTState=PreOperational
705 Heartbeat_Drive5 NMTState=PreOperational
706 Heartbeat_Drive6 NMTState=PreOperational
000 NMT Command=Start NodeId=0
701 Heartbeat_Drive1 NMTState=Operational
702 Heartbeat_Drive2 NMTState=Operational
703 Heartbeat_Drive3 NMTState=Operational
704 Heartbeat_Drive4 NMTState=Operational
705 Heartbeat_Drive5 NMTState=Operational
706 Heartbeat_Drive6 NMTState=Operational
080 SYNC
201 RPDO1_Drive1 Controlword=15 TargetTorque=100.0
202 RPDO1_Drive2 Controlword=6 TargetTorque=-100.0
203 RPDO1_Drive3 Controlword=7 TargetTorque=25.0
204 RPDO1_Drive4 Controlword=15 TargetTorque=-25.0
205 RPDO1_Drive5 Controlword=128 TargetTorque=0.0
206 RPDO1_Drive6 Controlword=31 TargetTorque=3276.7
301 RPDO2_Drive1 TargetPosition=360.0
302 RPDO2_Drive2 TargetPosition=-360.0
303 RPDO2_Drive3 TargetPosition=180.0
304 RPDO2_Drive4 TargetPosition=-90.0
305 RPDO2_Drive5 TargetPosition=0.0
306 RPDO2_Drive6 TargetPosition=4718591.997802734375
181 TPDO1_Drive1 Statusword=567 PositionActual=90.0 TorqueActual=50.0
182 TPDO1_Drive2 Statusword=592 PositionActual=-50.0009765625 TorqueActual=-0.1
183 TPDO1_Drive3 Statusword=561 PositionActual=80.000244140625 TorqueActual=0.1
184 TPDO1_Drive4 Statusword=563 PositionActual=0.999755859375 TorqueActual=-3276.8
185 TPDO1_Drive5 Statusword=536 PositionActual=-4718592.0 TorqueActual=123.4
186 TPDO1_Drive6 Statusword=4663 PositionActual=0.002197265625 TorqueActual=0.0
080 SYNC
081 EMCY_Drive1 ErrorCode=FollowingError ErrorRegister=33 VendorData=21542142465
082 EMCY_Drive2 ErrorCode=OverCurrent ErrorRegister=3 VendorData=0
086 EMCY_Drive6 ErrorCode=DeviceSpecific ErrorRegister=129 VendorData=21542142465
081 EMCY_Drive1 ErrorCode=ErrorReset ErrorRegister=0 VendorData=0
000 NMT Command=Stop NodeId=3
703 Heartbeat_Drive3 NMTState=Stopped
000 NMT Command=EnterPreOperational NodeId=4
704 Heartbeat_Drive4 NMTState=PreOperational
000 NMT Command=ResetNode NodeId=5
705 Heartbeat_Drive5 NMTState=BootUp'

# The markers of the shared recorder are dropped from the logs compared here.
start_dump() { candump_start "$tmp/raw.log" "$IFACE"; }

# stop_dump FILE: send the end marker and stop candump; FILE gets what it
# recorded before the marker, markers dropped.  1 when the end marker is
# missing from the recording.
stop_dump() {
    candump_stop
    grep -v -e " $IFACE 7FF#" -e " $IFACE 7FE#" "$tmp/raw.log" >"$1"
    grep -q " $IFACE 7FE#" "$tmp/raw.log"
}

# check_decode NAME LOG [NAME LOG]...: `cantools decode` of every LOG (one
# run for all: Python starts slowly in the emulated guest) must match
# EXPECTED line by line.
check_decode() {
    local args=() all=$tmp/all.log out
    : >"$all"
    while [ $# -gt 0 ]; do
        args+=("$1" "$(grep -c . "$2")")
        cat "$2" >>"$all"
        shift 2
    done
    if ! out=$("$PY" -m cantools decode -s "$DBC" <"$all" 2>&1); then
        fail "cantools decode failed: $out"
        return
    fi
    printf '%s\n' "$out" >"$tmp/decoded.txt"
    local res
    res=$(EXPECTED=$EXPECTED "$PY" - "$tmp/decoded.txt" "${args[@]}" <<'EOF'
import os, re, sys
decoded = [l for l in open(sys.argv[1]).read().splitlines() if l.strip()]
want = os.environ["EXPECTED"].splitlines()
line_re = re.compile(r"^\(\d+\.\d+\) \S+ ([0-9A-F]{3})#([0-9A-F]*) :: (\w+)\((.*)\)$")
ok = bad = 0

def same(w, g):
    try:
        return abs(float(w) - float(g)) <= 1e-9 * max(1.0, abs(float(w)))
    except ValueError:
        return w == g

def compare(name, got):
    global ok, bad
    bad0 = bad
    for i, w in enumerate(want):
        wid, wname, *wsigs = w.split()
        g = got[i] if i < len(got) else ""
        m = line_re.match(g)
        if not m:
            print(f"FAIL {name} frame {i + 1}: expected {w}, got '{g}'"); bad += 1; continue
        gid, data, gname, body = m.groups()
        gsigs = {}
        for part in filter(None, body.split(", ")):
            k, v = part.split(": ", 1)
            gsigs[k] = v.split(" ")[0]  # drop the unit
        wsig = dict(s.split("=", 1) for s in wsigs)
        if gid != wid or gname != wname or set(gsigs) != set(wsig) or \
                not all(same(wsig[k], gsigs[k]) for k in wsig):
            print(f"FAIL {name} frame {i + 1} ({gid}#{data}): expected {w}, got {gname} {gsigs}")
            bad += 1
        else:
            ok += 1
    if len(got) != len(want):
        print(f"FAIL {name}: {len(got)} frames, {len(want)} expected"); bad += 1
    else:
        ok += 1
    if bad == bad0:
        print(f"PASS {name}: all {len(want)} frames decode to the hand-computed values")

pos = 0
args = sys.argv[2:]
for name, n in zip(args[::2], args[1::2]):
    compare(name, decoded[pos:pos + int(n)])
    pos += int(n)
if pos != len(decoded):
    print(f"FAIL cantools decoded {len(decoded)} lines from {pos} frames"); bad += 1
print(f"RESULT {ok} {bad}")
EOF
)
    grep -v '^RESULT ' <<<"$res"
    local p f
    read -r _ p f <<<"$(grep '^RESULT ' <<<"$res")"
    if [ -z "${p:-}" ]; then fail "no result from the comparison"; return; fi
    passed=$((passed + p)); failed=$((failed + f))
}

frames() { sed 's/^([0-9.]*) [^ ]* //' "$1"; }   # ID#DATA per line (no process substitution:
                                                 # the vcan guest has no /dev/fd)

for tool in candump cansend canplayer; do
    command -v "$tool" >/dev/null || { fail "$tool not found (apt-get install can-utils)"; finish; }
done
need dbc "$PY"

# 1. Record our lib's frames.
if start_dump; then pass "candump is recording (marker seen)"; else fail "candump never showed a marker"; finish; fi
out=$("$B/tests/integration/trace_frames" "$IFACE" 2>&1); rc=$?
echo "$out"
[ "$rc" -eq 0 ] && pass "trace_frames sent its frames" || fail "trace_frames: status $rc"
if stop_dump "$tmp/recorded.log"; then pass "end marker seen: recording complete"; else fail "no end marker from candump"; fi
echo "recorded $(wc -l <"$tmp/recorded.log") frames, e.g.:"
sed -n '1p;22p;34p;41p' "$tmp/recorded.log" | sed 's/^/    /'
[ -n "$SAVE" ] && cp "$tmp/recorded.log" "$SAVE" && echo "saved the trace as $SAVE"

# 2. The recording and the committed trace, decoded.
if [ -f "$COMMITTED" ]; then
    check_decode "recorded trace" "$tmp/recorded.log" "$COMMITTED" "$COMMITTED"
else
    fail "$COMMITTED is missing"
    check_decode "recorded trace" "$tmp/recorded.log"
fi

# 3. Replay the recording, record it again.
if start_dump; then pass "second candump is recording (marker seen)"; else fail "second candump never showed a marker"; finish; fi
if canplayer -I "$tmp/recorded.log" "$IFACE=$IFACE"; then pass "canplayer replayed the log"; else fail "canplayer failed"; fi
if stop_dump "$tmp/replayed.log"; then pass "end marker seen: replay recorded"; else fail "no end marker after the replay"; fi
frames "$tmp/recorded.log" >"$tmp/recorded.frames"
frames "$tmp/replayed.log" >"$tmp/replayed.frames"
if [ -s "$tmp/recorded.frames" ] && cmp -s "$tmp/recorded.frames" "$tmp/replayed.frames"; then
    pass "replayed frames equal the recorded ones ($(wc -l <"$tmp/replayed.log") frames, ids and data in order)"
else
    fail "replayed frames differ from the recorded ones:"
    diff "$tmp/recorded.frames" "$tmp/replayed.frames" | head -20
fi
finish
