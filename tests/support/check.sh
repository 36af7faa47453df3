# The pass/fail counting of the shell checks; source it, then:
#   pass NAME / fail NAME   count one, print "PASS NAME" / "FAIL NAME"
#   check NAME COND...      COND is a command; its status decides
#   below NAME VALUE BOUND  passes when VALUE is a finite number < BOUND
#   holds NAME EXPR VAR=VALUE...
#                           passes when every VALUE is a finite number and
#                           the awk expression EXPR over the VARs is true
#                           (an empty VALUE, e.g. from a script that died,
#                           fails instead of comparing as 0)
#   tally NAME N OUTPUT     counts OUTPUT's PASS/FAIL lines; fails NAME
#                           unless there are exactly N of them
#   absorb NAME RC OUTPUT   adds the counts of OUTPUT's last "LABEL: N passed,
#                           M failed" line, the summary of a sub-check NAME
#                           that ended with status RC; no such line, or an RC
#                           other than 0 with no failure counted, fails NAME
#   summary LABEL           the last line "LABEL: N passed, M failed", which
#                           tests/integration/run and make check read; status
#                           1 on any failure
#   need LABEL PROG...      each PROG is an executable path (with a /) or a
#                           command on PATH; the first missing one fails, and
#                           the script ends with LABEL's summary and status 1
#   $PY                     the Python of the checks: the venv's (tools/setup-deps
#                           --python), also where only the standard library is
#                           used, since the python3 on PATH may be a wrapper
#                           (pyenv's shim takes ~10 s a start in the emulated
#                           guest; the venv's, ~2 s)
PY=${HX_VENV:-build/venv}/bin/python3
passed=0 failed=0
pass() { passed=$((passed + 1)); echo "PASS $*"; }
fail() { failed=$((failed + 1)); echo "FAIL $*"; }
check() { local name=$1; shift; if "$@"; then pass "$name"; else fail "$name"; fi; }
is_number() { [[ $1 =~ ^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$ ]]; }
below() {
    if is_number "$2" && awk -v x="$2" -v b="$3" 'BEGIN { exit !(x < b) }'; then
        pass "$1: $2 < $3"
    else
        fail "$1: $2, bound $3"
    fi
}
holds() {
    local name=$1 expr=$2 a args=()
    shift 2
    for a in "$@"; do
        if ! is_number "${a#*=}"; then
            fail "$name: ${a%%=*} is '${a#*=}', not a number"
            return
        fi
        args+=(-v "$a")
    done
    if awk "${args[@]}" "BEGIN { exit !($expr) }"; then pass "$name"; else fail "$name"; fi
}
tally() {
    local p f
    p=$(grep -c '^PASS' <<<"$3"); f=$(grep -c '^FAIL' <<<"$3")
    passed=$((passed + p)); failed=$((failed + f))
    [ $((p + f)) -eq "$2" ] || fail "$1: $((p + f)) verdicts, $2 expected: $(tail -n 3 <<<"$3")"
}
absorb() {
    local p f
    read -r p f <<<"$(sed -n 's/^[A-Za-z0-9_-]*: \([0-9]*\) passed, \([0-9]*\) failed.*/\1 \2/p' <<<"$3" | tail -n1)"
    if [ -z "${p:-}" ]; then
        fail "$1 printed no summary (status $2)"
    elif [ "$2" -ne 0 ] && [ "$f" -eq 0 ]; then
        fail "$1 ended with status $2 and no failure counted"
    fi
    passed=$((passed + ${p:-0})); failed=$((failed + ${f:-0}))
}
summary() { echo "$1: $passed passed, $failed failed"; [ "$failed" -eq 0 ]; }
need() {
    local label=$1 p; shift
    for p in "$@"; do
        if [[ $p == */* ]]; then
            [ -x "$p" ] && continue
            case $p in
                */bin/python3) fail "no $p: run tools/setup-deps --python" ;;
                *) fail "no $p: make programs first" ;;
            esac
        else
            command -v "$p" >/dev/null && continue
            fail "$p is not on PATH"
        fi
        summary "$label"
        exit 1
    done
}
