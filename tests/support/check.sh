# The pass/fail counting of the shell checks; source it, then:
#   pass NAME / fail NAME   count one, print "PASS NAME" / "FAIL NAME"
#   check NAME COND...      COND is a command; its status decides
#   below NAME VALUE BOUND  passes when VALUE is a finite number < BOUND
#   summary LABEL           the last line "LABEL: N passed, M failed", which
#                           tests/integration/run and make check read; status
#                           1 on any failure
#   need LABEL PROG...      each PROG is an executable path (with a /) or a
#                           command on PATH; the first missing one fails, and
#                           the script ends with LABEL's summary and status 1
passed=0 failed=0
pass() { passed=$((passed + 1)); echo "PASS $*"; }
fail() { failed=$((failed + 1)); echo "FAIL $*"; }
check() { local name=$1; shift; if "$@"; then pass "$name"; else fail "$name"; fi; }
below() {
    if [[ $2 =~ ^[0-9.eE+-]+$ ]] && awk -v x="$2" -v b="$3" 'BEGIN { exit !(x < b) }'; then
        pass "$1: $2 < $3"
    else
        fail "$1: $2, bound $3"
    fi
}
summary() { echo "$1: $passed passed, $failed failed"; [ "$failed" -eq 0 ]; }
need() {
    local label=$1 p; shift
    for p in "$@"; do
        if [[ $p == */* ]]; then
            [ -x "$p" ] && continue
            fail "no $p: make programs first"
        else
            command -v "$p" >/dev/null && continue
            fail "$p is not on PATH"
        fi
        summary "$label"
        exit 1
    done
}
