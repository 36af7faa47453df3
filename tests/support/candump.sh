# candump as a recorder known to be recording, and known to have written
# everything when stopped; source it, then:
#   candump_start LOG IFACE...  candump -L on the interfaces into LOG; returns
#                               0 once candump has printed a 0x7FF marker
#                               sent on the first interface (a new one every
#                               0.5 s, 40 at most), 1 if it never did.
#   candump_stop                sends a 0x7FE end marker on that interface,
#                               waits until candump has printed it, stops
#                               candump: LOG then holds every frame up to the
#                               end marker (the markers included).
# candump binds every interface's socket before it reads any, so a marker
# seen on one means all are recording.  The frames flow candump -> tee (LOG,
# and a FIFO the shell reads only for the start marker; after it a grep
# waits there for the end marker, and tee -p keeps writing LOG once the grep
# has gone).  Needs can-utils (candump, cansend) and coreutils' tee.
CANDUMP_PID=
_cd_dir= _cd_iface= _cd_tee= _cd_grep=
candump_start() {
    local log=$1 i line fd
    _cd_iface=$2
    shift
    _cd_dir=$(mktemp -d)
    mkfifo "$_cd_dir/raw" "$_cd_dir/view"
    # 8 MiB of socket buffer: when the reader of the view FIFO lags (an
    # emulated guest under load), tee and then candump wait, and the frames
    # meanwhile queue in the socket instead of being dropped.
    candump -L -r 8388608 "$@" >"$_cd_dir/raw" &
    CANDUMP_PID=$!
    tee -p "$log" <"$_cd_dir/raw" >"$_cd_dir/view" &
    _cd_tee=$!
    exec {fd}<"$_cd_dir/view"
    for ((i = 0; i < 40; i++)); do
        cansend "$_cd_iface" "$(printf '7FF#5A%02X' "$i")" || break
        while read -r -t 0.5 -u "$fd" line; do
            case $line in
                *" $_cd_iface 7FF#"*)
                    grep -q -m1 " $_cd_iface 7FE#" <&"$fd" &
                    _cd_grep=$!
                    exec {fd}<&-
                    return 0 ;;
            esac
        done
    done
    exec {fd}<&-
    candump_stop
    return 1
}
candump_stop() {
    if [ -n "$_cd_grep" ]; then
        cansend "$_cd_iface" 7FE#E0 && wait "$_cd_grep"
    fi
    [ -n "$CANDUMP_PID" ] && kill "$CANDUMP_PID" 2>/dev/null
    [ -n "$CANDUMP_PID" ] && wait "$CANDUMP_PID" 2>/dev/null
    [ -n "$_cd_tee" ] && wait "$_cd_tee" 2>/dev/null
    [ -n "$_cd_dir" ] && rm -rf "$_cd_dir"
    CANDUMP_PID= _cd_dir= _cd_tee= _cd_grep=
}
