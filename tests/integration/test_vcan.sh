#!/usr/bin/env bash
# Integration test for the vcan tooling (tools/vcan-up, tools/vcan-vm,
# tools/with-vcan) and for what the CANopen tests rely on: frames through a
# vcan, exit statuses out of the VM, and error frames (bus-off,
# error-passive) reaching only sockets that asked for them.  Also how
# with-vcan's --timeout and vcan-vm handle a Ctrl-C: the command gets it,
# and a tool that dies of it dies of it too, so that the calling shell
# stops instead of carrying on.
#
# The SocketCAN checks run through tools/with-vcan, so on a kernel without
# CAN they run inside the QEMU guest.  Every check prints PASS or FAIL; the
# last line is "vcan: N passed, M failed" and the exit status is non-zero on
# any failure.  Nothing is skipped: a machine that can provide no vcan fails.
#
# Synchronisation is by events, never by sleeping: candump is known to be
# listening once it has printed a frame we sent for that purpose, and "not
# received" is shown by a later frame arriving first (a vcan delivers to each
# socket in send order).  Timeouts only bound a failure.  The boot times
# printed at the end are a report, not a check.
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
self=$here/$(basename "${BASH_SOURCE[0]}")
repo=$(cd "$here/../.." && pwd)
tools=$repo/tools

if [ "${1:-}" = --inner ]; then
    # Runs where the vcan is: on the host or in the guest.
    iface=${VCAN_IFACE:-vcan0}
    echo "inner: via ${WITH_VCAN:-?} on $iface, kernel $(uname -r)"
    # The venv's interpreter when there is one: the python3 on PATH may be a
    # wrapper (pyenv's shim takes ~10 s a start in the emulated guest).
    venv=${HX_VENV:-build/venv}
    [[ $venv == /* ]] || venv=$repo/$venv
    py=$venv/bin/python3
    [ -x "$py" ] || py=python3
    exec "$py" - "$iface" <<'PY'
import os, select, shutil, socket, struct, subprocess, sys

iface = sys.argv[1]
passed = failed = 0

def check(ok, name, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"PASS: {name}")
    else:
        failed += 1
        print(f"FAIL: {name}" + (f": {detail}" if detail else ""))
    sys.stdout.flush()

# From <linux/can.h>, <linux/can/raw.h> and <linux/can/error.h>, written out
# rather than taken from Python's socket module so the test states them.
CAN_EFF_FLAG = 0x80000000
CAN_ERR_FLAG = 0x20000000
CAN_ERR_MASK = 0x1FFFFFFF
CAN_ERR_CRTL = 0x00000004
CAN_ERR_BUSOFF = 0x00000040
CAN_ERR_CRTL_TX_PASSIVE = 0x20
SOL_CAN_RAW = 101            # SOL_CAN_BASE (100) + CAN_RAW (1)
CAN_RAW_ERR_FILTER = 2
CAN_RAW_FD_FRAMES = 5
CAN_FRAME = struct.Struct("=IB3x8s")     # struct can_frame, 16 bytes
CANFD_FRAME = struct.Struct("=IBB2x64s") # struct canfd_frame, 72 bytes

def raw_socket(err_mask=None, fd=False):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    if err_mask is not None:
        s.setsockopt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, struct.pack("=I", err_mask))
    if fd:
        s.setsockopt(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, struct.pack("=i", 1))
    s.bind((iface,))
    s.settimeout(5.0)        # bounds a failure only
    return s

def send(s, can_id, data):
    s.send(CAN_FRAME.pack(can_id, len(data), data.ljust(8, b"\0")))

def recv(s):
    """(can_id, data) of the next frame, or None after the failure bound."""
    try:
        raw = s.recv(CANFD_FRAME.size)
    except socket.timeout:
        return None
    if len(raw) == CANFD_FRAME.size:
        can_id, length, _flags, data = CANFD_FRAME.unpack(raw)
    else:
        can_id, length, data = CAN_FRAME.unpack(raw)
    return can_id, data[:length]

tools = [t for t in ("candump", "cansend", "canbusload") if not shutil.which(t)]
check(not tools, "can-utils candump, cansend, canbusload are on PATH",
      "missing " + " ".join(tools) + " (apt-get install can-utils)")
if tools:
    print(f"inner: {passed} passed, {failed} failed")
    sys.exit(1)

# (a) cansend -> candump.  candump is ready once it prints a sync frame
# that we keep sending until it shows up.
SYNC_ID = 0x7FF
tx = raw_socket()
cmd = ["candump", "-L", iface]
if shutil.which("stdbuf"):
    cmd = ["stdbuf", "-oL"] + cmd
dump = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

def dump_line(bound_s):
    r, _, _ = select.select([dump.stdout], [], [], bound_s)
    return dump.stdout.readline() if r else None

ready = False
for attempt in range(100):
    send(tx, SYNC_ID, b"\x5e\xed")
    line = dump_line(0.1)   # one retry interval: candump may not be bound yet
    if line and f"{SYNC_ID:03X}#" in line:
        ready = True
        break
    if dump.poll() is not None:
        break
check(ready, "candump is listening (saw a sync frame)",
      f"candump exited {dump.poll()}: {dump.stderr.read() if dump.poll() is not None else ''}")
if ready:
    sent_id, sent_data = "123", "DEADBEEF01020304"
    rc = subprocess.run(["cansend", iface, f"{sent_id}#{sent_data}"]).returncode
    check(rc == 0, "cansend exits 0", f"exit status {rc}")
    got = None
    for _ in range(200):     # skip sync frames still queued from the retries
        line = dump_line(5.0)
        if not line:
            break
        fields = line.split()
        if len(fields) >= 3 and not fields[2].startswith(f"{SYNC_ID:03X}#"):
            got = fields
            break
    want = [iface, f"{sent_id}#{sent_data}"]
    check(got is not None and got[1:3] == want,
          f"candump receives cansend's frame {sent_id}#{sent_data}",
          f"got {got[1:3] if got else 'nothing'}, want {want}")
dump.terminate()
dump.wait()

# (a) cansend -> a raw socket bound before the send: extended id, and CAN FD.
rx = raw_socket(fd=True)
rc = subprocess.run(["cansend", iface, "18FEF100#0102030405060708"]).returncode
f = recv(rx)
check(rc == 0 and f == (0x18FEF100 | CAN_EFF_FLAG, bytes(range(1, 9))),
      "raw socket receives cansend's extended frame 18FEF100#0102030405060708",
      f"cansend {rc}, got {f}")
payload = bytes(range(0x10, 0x10 + 12))
rc = subprocess.run(["cansend", iface, "0AB##1" + payload.hex().upper()]).returncode
f = recv(rx)
check(rc == 0 and f == (0x0AB, payload),
      "raw socket receives cansend's 12-byte CAN FD frame",
      f"cansend {rc}, got {f}")
rx.close()

# (c) error frames: only sockets with CAN_RAW_ERR_FILTER get them, and only
# the classes in their mask.
rx_all = raw_socket(err_mask=CAN_ERR_MASK)
rx_busoff = raw_socket(err_mask=CAN_ERR_BUSOFF)
rx_plain = raw_socket()
MARKER = (0x321, b"END")
passive = (CAN_ERR_FLAG | CAN_ERR_CRTL, bytes([0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 0, 0]))
busoff = (CAN_ERR_FLAG | CAN_ERR_BUSOFF, bytes(8))
try:
    send(tx, *passive)
    send(tx, *busoff)
    send(tx, *MARKER)
    sent = True
except OSError as e:
    sent = False
    check(False, "send error frames with CAN_ERR_FLAG from a raw socket", str(e))
if sent:
    a, b, c = recv(rx_all), recv(rx_all), recv(rx_all)
    check(a == passive and a[0] & CAN_ERR_FLAG and a[1][1] == CAN_ERR_CRTL_TX_PASSIVE,
          "error filter CAN_ERR_MASK: gets CAN_ERR_CRTL with data[1]=CAN_ERR_CRTL_TX_PASSIVE",
          f"got {a}")
    check(b == busoff and b[0] & CAN_ERR_BUSOFF,
          "error filter CAN_ERR_MASK: gets CAN_ERR_BUSOFF", f"got {b}")
    check(c == MARKER, "error filter CAN_ERR_MASK: then the ordinary frame", f"got {c}")
    a, b = recv(rx_busoff), recv(rx_busoff)
    check(a == busoff and b == MARKER,
          "error filter CAN_ERR_BUSOFF only: gets bus-off, not error-passive",
          f"got {a} then {b}")
    a = recv(rx_plain)
    check(a == MARKER, "no error filter: gets no error frame, only the ordinary one",
          f"first frame was {a}")
print(f"inner: {passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
PY
fi

passed=0 failed=0
pass() { echo "PASS: $*"; passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }
check_eq() {   # NAME GOT WANT
    if [ "$2" = "$3" ]; then pass "$1"; else fail "$1: got '$2', want '$3'"; fi
}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/test_vcan.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# sigint_group NAME READY CMD...: CMD in a process group of its own, its
# stdout and stderr on a FIFO; once it has printed a line matching the
# regex READY, SIGINT to the group, as a Ctrl-C at a terminal sends it.
# CMD starts with SIGINT at its default: a shell that ran this script in the
# background without job control (CI's, a nohup) hands it on ignored, and a
# signal ignored on entry to bash cannot be trapped.  Sets lines
# (everything it printed) and rc.
sigint_group() {
    local name=$1 ready=$2 line fd pid st=0
    shift 2
    rm -f "$tmp/group.fifo"; mkfifo "$tmp/group.fifo"
    set -m
    env --default-signal=INT "$@" >"$tmp/group.fifo" 2>&1 &
    pid=$!
    set +m
    exec {fd}<"$tmp/group.fifo"
    lines=
    while IFS= read -r -t 60 -u "$fd" line; do
        lines+=$line$'\n'
        [[ $line =~ $ready ]] && break
    done
    kill -INT -- -"$pid"
    # The rest, up to EOF: a read that times out means it did not stop.
    while :; do IFS= read -r -t 60 -u "$fd" line || { st=$?; break; }; lines+=$line$'\n'; done
    if [ "$st" -gt 128 ]; then
        kill -KILL -- -"$pid"
        fail "$name: still running 60 s after SIGINT"
    fi
    exec {fd}<&-
    wait "$pid"; rc=$?
}

if [ "${1:-}" = --with-vcan ]; then
    # Runs where the vcan is (the guest): tools/with-vcan's --timeout on the
    # host path, which runs COMMAND under timeout(1).
    "$tools/with-vcan" -q --timeout 1 -- sleep 30 2>"$tmp/err"; rc=$?
    check_eq "with-vcan --timeout 1 on 'sleep 30' exits 124" "$rc" 124
    grep -q 'timed out' "$tmp/err" && pass "with-vcan --timeout says it timed out" ||
        fail "with-vcan --timeout says it timed out: stderr was '$(cat "$tmp/err")'"
    "$tools/with-vcan" -q --timeout 60 -- sh -c 'exit 124' 2>"$tmp/err"; rc=$?
    check_eq "with-vcan --timeout 60 on 'exit 124' exits 124" "$rc" 124
    check_eq "with-vcan: the command's own 124 is not called a timeout" "$(cat "$tmp/err")" ""
    # A Ctrl-C reaches the command (timeout(1) runs it in a group of its own)...
    sigint_group "with-vcan --timeout, SIGINT" '^ready$' "$tools/with-vcan" -q --timeout 30 -- \
        sh -c 'trap "echo got INT; exit 7" INT; echo ready; while :; do sleep 0.1; done'
    check_eq "with-vcan --timeout: SIGINT reaches the command (it says 'got INT')" "$(grep -cx 'got INT' <<<"$lines")" 1
    check_eq "with-vcan --timeout: then exits with the command's status" "$rc" 7
    # ...and when it dies of it, with-vcan does too, so that a calling shell stops.
    sigint_group "with-vcan --timeout, SIGINT, the command dies" '^ready$' bash -c \
        '"$@"; echo "the caller carried on: status $?"' _ "$tools/with-vcan" -q --timeout 30 -- \
        sh -c 'echo ready; exec sleep 60'
    check_eq "with-vcan --timeout: dies of SIGINT with the command, its caller stops (status 130)" \
        "$rc $(grep -c 'carried on' <<<"$lines")" "130 0"
    echo "with-vcan: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
    exit
fi

# nested NAME OUTPUT STATUS: the PASS and FAIL lines of a run of this script
# elsewhere (OUTPUT, which exited with STATUS) counted here; a run that
# failed without a FAIL line, or reported nothing, is a failure of its own.
nested() {
    local p f
    p=$(grep -c '^PASS: ' "$2"); f=$(grep -c '^FAIL: ' "$2")
    passed=$((passed + p)); failed=$((failed + f))
    if [ "$3" -ne 0 ] && [ "$f" -eq 0 ]; then
        fail "$1: exit status $3"
    elif [ "$p" -eq 0 ]; then
        fail "$1: none reported"
    fi
}

# ---- SocketCAN checks, wherever with-vcan finds a vcan ---------------------
echo "== SocketCAN checks (tools/with-vcan)"
"$tools/with-vcan" --timeout 300 -- "$self" --inner >"$tmp/inner" 2>"$tmp/inner.err"
rc=$?
cat "$tmp/inner.err" "$tmp/inner"
nested "with-vcan ran the SocketCAN checks" "$tmp/inner" "$rc"

# ---- with-vcan --timeout where a vcan is ----------------------------------
echo "== tools/with-vcan --timeout (in the guest, where vcan0 is the host's)"
"$tools/vcan-vm" --timeout 300 -- "$self" --with-vcan >"$tmp/wv" 2>&1
rc=$?
cat "$tmp/wv"
nested "the with-vcan checks in the guest" "$tmp/wv" "$rc"

# ---- vcan-vm: exit statuses, streams, writable shares, timeouts -----------
echo "== tools/vcan-vm"
"$tools/vcan-vm" -- sh -c 'exit 7'; check_eq "vcan-vm -- sh -c 'exit 7' exits 7" "$?" 7

"$tools/vcan-vm" --rw "$tmp" -e HX_PROBE=marker -- \
    sh -c 'echo "out $HX_PROBE $(pwd)"; echo err >&2; echo written >"$1/from-guest"' sh "$tmp" \
    >"$tmp/out" 2>"$tmp/err"
rc=$?
check_eq "vcan-vm -- (a command that succeeds) exits 0" "$rc" 0
check_eq "guest stdout is the command's alone, with -e VAR and the cwd" \
    "$(cat "$tmp/out")" "out marker $(pwd -P)"
check_eq "guest stderr is the command's alone" "$(cat "$tmp/err")" err
check_eq "--rw DIR: a file the guest wrote is on the host" \
    "$(cat "$tmp/from-guest" 2>/dev/null)" written

"$tools/vcan-vm" --timeout 2 -- sleep 300 2>"$tmp/err"
rc=$?
check_eq "--timeout 2 on 'sleep 300' exits 124" "$rc" 124
grep -q 'timed out' "$tmp/err" && pass "--timeout says it timed out" ||
    fail "--timeout says it timed out: stderr was '$(cat "$tmp/err")'"

"$tools/vcan-vm" --boot-timeout 1 -- true 2>"$tmp/err"
rc=$?
check_eq "a VM that cannot boot in time (--boot-timeout 1) exits 125" "$rc" 125
grep -q 'VM failure' "$tmp/err" && pass "a VM failure says so" ||
    fail "a VM failure says so: stderr was '$(cat "$tmp/err")'"

# SIGINT while the guest boots (vcan-vm -v says when it starts to).
sigint_group "vcan-vm, SIGINT" '^vcan-vm: booting ' bash -c \
    '"$@"; echo "the caller carried on"' _ "$tools/vcan-vm" -v -- sleep 300
check_eq "vcan-vm dies of SIGINT, its caller stops (status 130, no 'carried on')" \
    "$rc $(grep -c 'carried on' <<<"$lines")" "130 0"
check_eq "vcan-vm on SIGINT says so" "$(grep -c 'vcan-vm: interrupted' <<<"$lines")" 1

# ---- report: launch-to-command time -----------------------------------------
# vcan-vm -v says when the guest started the command; the wall time also
# counts QEMU start-up and the power-off after the command.
starts=() walls=()
for i in 1 2 3; do
    t0=${EPOCHREALTIME/[.,]/}
    "$tools/vcan-vm" -v -- true 2>"$tmp/err"; rc=$?
    t1=${EPOCHREALTIME/[.,]/}
    check_eq "vcan-vm -- true exits 0 (timing run $i)" "$rc" 0
    ms=$(sed -n 's/.*command started \([0-9]*\) ms after launch.*/\1/p' "$tmp/err")
    [ -n "$ms" ] && starts+=("$ms")
    walls+=($(( (t1 - t0) / 1000 )))
done
median() { printf '%s\n' "$@" | sort -n | awk '{ v[NR] = $1 } END { if (NR) print v[int((NR + 1) / 2)]; else print "?" }'; }
echo "vcan-vm timing (median of ${#walls[@]}): launch to command start $(median "${starts[@]}") ms," \
     "whole run of 'true' $(median "${walls[@]}") ms"

echo "vcan: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
