/*
 * hx-co: a CANopen master's command line for a person at the bus (in the
 * spirit of CANopenLinux's cocomm): NMT commands, SDO reads and writes,
 * a scan of the node-IDs that answer, and a decoded live view of the
 * traffic.  Run `hx-co --help`.
 */
#include "decode.h"
#include "parse.h"

#include "hexavis/co_nmt.h"
#include "hexavis/co_sdo.h"
#include "hexavis/drivers/can_socketcan.h"
#include "hexavis/drivers/clock_posix.h"
#include "hexavis/drivers/host_out.h"
#include "hexavis/status.h"

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

enum exit_code {
    EX_OK = 0,
    EX_FAIL = 1,    /* the node answered, but not with what was asked for */
    EX_USAGE = 2,
    EX_TIMEOUT = 3,
    EX_ABORT = 4,
    EX_BUS = 5
};

#define DEFAULT_IFACE "can0"
#define DEFAULT_SDO_TIMEOUT_MS 500u
#define DEFAULT_SCAN_TIMEOUT_MS 100u
#define SEND_TIMEOUT_US 100000
#define UPLOAD_MAX 65536u

typedef struct opts {
    const char *iface;
    uint32_t timeout_ms;
    bool timeout_given;
    bool machine;
    bool quiet;
} opts;

/* The device is big (its TX queue slots), so it lives here, not on the stack. */
static hx_can_socketcan sc;
static uint8_t upload_buf[UPLOAD_MAX];

static const char *prog = "hx-co";

static void msg(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void msg(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static int usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '%s %s--help'.\n", prog, cmd != NULL ? cmd : "");
    return EX_USAGE;
}

static uint64_t now_ns(void)
{
    uint64_t t = 0;
    hx_clock_now_ns(hx_clock_posix(), &t);
    return t;
}

/* ---- help -------------------------------------------------------------- */

static const char help_top[] =
    "Usage: hx-co [OPTIONS] COMMAND [ARGS...]\n"
    "\n"
    "Talk CANopen (CiA 301) to the nodes on a SocketCAN interface.\n"
    "\n"
    "Commands:\n"
    "  nmt NODE|all CMD                send an NMT command (start, stop, preop,\n"
    "                                  reset-node, reset-comm)\n"
    "  read NODE INDEX SUB TYPE        SDO upload; print the value\n"
    "  write NODE INDEX SUB TYPE VALUE SDO download\n"
    "  scan [FROM-TO]                  list the nodes that answer an SDO read of 0x1000\n"
    "  monitor [--dbc-like] [-n COUNT] [--duration-ms MS]\n"
    "                                  decode the traffic live until Ctrl-C\n"
    "  help [COMMAND]                  this text, or a command's\n"
    "\n"
    "Options (before the command):\n"
    "  -i, --iface NAME       CAN interface (default: $HX_CO_IFACE, else " DEFAULT_IFACE ")\n"
    "  -t, --timeout MS       SDO response timeout, 1..60000 (default 500; scan: 100)\n"
    "  -m, --machine          machine-friendly output: bare values, fixed columns\n"
    "  -q, --quiet            no progress messages on stderr\n"
    "  -h, --help             this text; `hx-co COMMAND --help` for a command\n"
    "\n"
    "NODE is 1..127; numbers are decimal or hex with 0x.  TYPE is one of u8 u16\n"
    "u32 i8 i16 i32 string hex.\n"
    "\n"
    "Exit status: 0 ok, 1 unexpected answer (e.g. wrong size for TYPE) or standard\n"
    "output failed, 2 usage error, 3 timeout (no answer), 4 SDO transfer aborted,\n"
    "5 bus or interface error.\n";

static const char help_nmt[] =
    "Usage: hx-co [OPTIONS] nmt NODE|all CMD\n"
    "\n"
    "Send an NMT module-control command to one node (1..127) or to all (node 0).\n"
    "CMD: start (-> operational), stop (-> stopped), preop (-> pre-operational),\n"
    "     reset-node, reset-comm.  NMT is not confirmed: watch the heartbeat with\n"
    "     `hx-co monitor` to see the node follow.\n";

static const char help_read[] =
    "Usage: hx-co [OPTIONS] read NODE INDEX SUB TYPE\n"
    "\n"
    "Read object INDEX:SUB of NODE by SDO upload (expedited or segmented, as the\n"
    "node chooses) and print it as TYPE:\n"
    "  u8 u16 u32 i8 i16 i32  decimal (unsigned ones also in hex, unless -m); the\n"
    "                         object must have the type's size\n"
    "  string                 the text; bytes outside printable ASCII as \\xNN\n"
    "  hex                    the raw bytes in hex (space separated, unless -m)\n"
    "Example: hx-co -i vcan0 read 5 0x1008 0 string\n";

static const char help_write[] =
    "Usage: hx-co [OPTIONS] write NODE INDEX SUB TYPE VALUE\n"
    "\n"
    "Write VALUE to object INDEX:SUB of NODE by SDO download: expedited up to 4\n"
    "bytes, segmented above.  Integers are decimal or 0x hex and must fit TYPE\n"
    "(u8 0..255, i16 -32768..32767, ...).  string sends the bytes of VALUE (no\n"
    "terminator); hex sends bytes given as hex digit pairs, optionally separated\n"
    "by spaces or ':' (\"01 02 a0\", \"01:02:a0\", \"0102a0\").\n"
    "Example: hx-co -i vcan0 write 5 0x1017 0 u16 100\n";

static const char help_scan[] =
    "Usage: hx-co [OPTIONS] scan [FROM-TO] [-p N]\n"
    "\n"
    "Read 0x1000 (device type) from every node-ID in FROM-TO (default 1-127) and\n"
    "list those that answer, with their device profile (\"CiA 402 drive\" for\n"
    "profile 402).  Requests go out to up to N nodes at once (default: all), each\n"
    "with the -t timeout (default 100 ms here), so a full scan takes about one\n"
    "timeout.  Exit status 3 when no node answers.\n"
    "  -p, --parallel N   at most N requests outstanding (1..127)\n";

static const char help_monitor[] =
    "Usage: hx-co [OPTIONS] monitor [--dbc-like] [-n COUNT] [--duration-ms MS]\n"
    "\n"
    "Print every frame on the bus, decoded: NMT commands, SYNC (counter),\n"
    "heartbeats (state, boot-up), EMCY (code, class, error register), the PDOs of\n"
    "the default drive layout (tools/can/hexavis-drives.dbc: statusword with its\n"
    "CiA 402 state, position in deg at 163840 increments per turn, torque in %),\n"
    "SDO frames summarised, anything else raw.  Each line starts with the\n"
    "driver's receive time in seconds since the monitor started.\n"
    "  --dbc-like          name messages and signals as the DBC does (cantools'\n"
    "                      single-line decode), e.g. Heartbeat_Drive5(NMTState: Operational)\n"
    "  -n, --count COUNT   stop after COUNT frames\n"
    "  --duration-ms MS    stop after MS milliseconds\n"
    "With -m a line is: TIME_NS COB-ID DLC DATA KIND NODE, a tab, the description.\n"
    "Stops on Ctrl-C (SIGINT) or SIGTERM too, with status 0, also when nobody reads\n"
    "its output (what is not yet written is then dropped); \"monitoring IFACE\" on\n"
    "stderr says it is listening.\n";

static const struct {
    const char *name;
    const char *help;
} helps[] = {
    {"nmt", help_nmt},   {"read", help_read},       {"write", help_write},
    {"scan", help_scan}, {"monitor", help_monitor},
};

static const char *command_help(const char *cmd)
{
    for (size_t i = 0; i < sizeof helps / sizeof helps[0]; i++)
        if (strcmp(helps[i].name, cmd) == 0)
            return helps[i].help;
    return NULL;
}

/* A command's status once its answer has gone to standard output: an
 * answer that did not arrive (a full disk, a closed pipe) is a failure. */
static int delivered(int ex, const char *what)
{
    if (hx_host_stdout_report(prog, what, true) == 0)
        return ex;
    return ex == EX_OK ? EX_FAIL : ex;
}

/* Print a help text: an answer like any other, exit 1 when it does not
 * reach its reader (a full disk), as the help says. */
static int help(const char *text)
{
    fputs(text, stdout);
    return delivered(EX_OK, "the help");
}

static bool wants_help(int argc, char **argv)
{
    for (int i = 0; i < argc; i++)
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0)
            return true;
    return false;
}

/* ---- the bus ----------------------------------------------------------- */

static int bus_error(const opts *o, int err, const char *what)
{
    char buf[320];
    hx_can_socketcan_strerror(err, o->iface, buf, sizeof buf);
    if (what != NULL)
        msg("%s (%s)", buf, what);
    else
        msg("%s", buf);
    return EX_BUS;
}

static int bus_open(const opts *o, const hx_can_filter *filters, size_t n_filters)
{
    hx_can_socketcan_config cfg;
    hx_can_socketcan_default_config(&cfg);
    cfg.txq_capacity = 160; /* a whole scan's requests */
    int err = hx_can_socketcan_init(&sc, &cfg);
    if (err == 0)
        err = hx_can_open(&sc.dev, o->iface);
    if (err != 0)
        return bus_error(o, err, NULL);
    if (filters != NULL) {
        err = hx_can_set_filters(&sc.dev, filters, n_filters);
        if (err != 0) {
            hx_can_close(&sc.dev);
            return bus_error(o, err, "setting the receive filter");
        }
    }
    return EX_OK;
}

/* Hand queued frames to the bus before closing (close would drop them). */
static int bus_close(const opts *o)
{
    int err = hx_can_flush(&sc.dev, 1000000);
    hx_can_close(&sc.dev);
    if (err != 0 && err != -ENOSYS)
        return bus_error(o, err, "sending");
    return EX_OK;
}

/* ---- argument parsing -------------------------------------------------- */

static int parse_node(const char *cmd, const char *s, bool allow_all, uint8_t *node)
{
    uint32_t v;
    if (allow_all && strcmp(s, "all") == 0) {
        *node = HX_NMT_NODE_ALL;
        return EX_OK;
    }
    if (hxco_parse_uint(s, HX_CO_NODE_ID_MAX, &v) != HXCO_POK || v < HX_CO_NODE_ID_MIN)
        return usage_error(cmd, "invalid node-ID '%s': expected 1..127%s", s,
                           allow_all ? " or all" : "");
    *node = (uint8_t)v;
    return EX_OK;
}

static int parse_object(const char *cmd, const char *si, const char *ss, uint16_t *index,
                        uint8_t *sub)
{
    uint32_t v;
    hxco_perr e = hxco_parse_uint(si, 0xFFFF, &v);
    if (e != HXCO_POK)
        return usage_error(cmd, "invalid index '%s': %s (0..0xffff)", si, hxco_perr_str(e));
    *index = (uint16_t)v;
    e = hxco_parse_uint(ss, 0xFF, &v);
    if (e != HXCO_POK)
        return usage_error(cmd, "invalid sub-index '%s': %s (0..0xff)", ss, hxco_perr_str(e));
    *sub = (uint8_t)v;
    return EX_OK;
}

static int parse_type(const char *cmd, const char *s, hxco_type *t)
{
    if (hxco_type_parse(s, t) != 0)
        return usage_error(cmd, "unknown type '%s': expected u8 u16 u32 i8 i16 i32 string hex", s);
    return EX_OK;
}

/* ---- SDO --------------------------------------------------------------- */

/* Drive one transfer to its end.  Returns the hx status of the transfer;
 * *bus_err gets a driver error (then the transfer is left unfinished). */
static int sdo_run(hx_sdo_client *c, uint32_t timeout_ms, int *bus_err)
{
    uint64_t deadline = UINT64_MAX;
    hx_can_frame tx, rx;
    bool ready;

    *bus_err = 0;
    for (;;) {
        uint64_t now = now_ns();
        int rc = hx_sdo_client_process(c, now, &tx, &ready);
        if (ready) {
            int e = hx_can_send(&sc.dev, &tx, SEND_TIMEOUT_US);
            if (e != 0) {
                *bus_err = e;
                return rc;
            }
            /* The client's response timer runs from the call that handed out the frame. */
            deadline = now + (uint64_t)timeout_ms * 1000000u;
        }
        if (rc != HX_EBUSY)
            return rc;
        /* Wake just past the deadline, so the next process() sees it passed. */
        int64_t wait_us = deadline > now ? (int64_t)((deadline - now) / 1000u) + 1 : 0;
        int e = hx_can_recv(&sc.dev, &rx, NULL, wait_us);
        if (e == 0)
            hx_sdo_client_rx(c, &rx);
        else if (e != -EAGAIN) {
            *bus_err = e;
            return HX_EBUSY;
        }
    }
}

/* Word a failed transfer and choose the exit status. */
static int sdo_failure(const opts *o, const hx_sdo_client *c, const char *verb, int rc, int bus_err)
{
    hx_sdo_client_result r;
    hx_sdo_client_result_get(c, &r);
    unsigned node = c->cfg.node_id;

    if (bus_err != 0) {
        char what[64];
        snprintf(what, sizeof what, "node %u: %s 0x%04x:%02x", node, verb, r.index, r.subindex);
        return bus_error(o, bus_err, what);
    }
    switch (rc) {
    case HX_ETIMEOUT:
        msg("node %u: no response to SDO within %lu ms (%s 0x%04x:%02x%s)", node,
            (unsigned long)o->timeout_ms, verb, r.index, r.subindex,
            r.size > 0 ? ", stopped mid-transfer" : "");
        return EX_TIMEOUT;
    case HX_EPROTO:
        if (r.origin == HX_SDO_ORIGIN_SERVER)
            msg("node %u: %s 0x%04x:%02x aborted: 0x%08lx %s", node, verb, r.index, r.subindex,
                (unsigned long)r.abort_code, hx_sdo_abort_str(r.abort_code));
        else
            msg("node %u: %s 0x%04x:%02x aborted by %s: 0x%08lx %s (the node's answer broke "
                "the SDO protocol)",
                node, verb, r.index, r.subindex, prog, (unsigned long)r.abort_code,
                hx_sdo_abort_str(r.abort_code));
        return EX_ABORT;
    case HX_ENOSPC:
        /* Without a size indicated, the upload only ran past the buffer. */
        if (r.size_indicated)
            msg("node %u: %s 0x%04x:%02x: the object is %lu bytes, more than the %u this tool "
                "reads",
                node, verb, r.index, r.subindex, (unsigned long)r.indicated_size, UPLOAD_MAX);
        else
            msg("node %u: %s 0x%04x:%02x: the object is larger than the %u bytes this tool reads",
                node, verb, r.index, r.subindex, UPLOAD_MAX);
        return EX_FAIL;
    default:
        msg("node %u: %s 0x%04x:%02x failed: %s", node, verb, r.index, r.subindex,
            hx_status_str(rc));
        return EX_FAIL;
    }
}

/* The NODE INDEX SUB TYPE that read and write start with. */
static int parse_target(const char *cmd, char **argv, uint8_t *node, uint16_t *index,
                        uint8_t *sub, hxco_type *t)
{
    int ex;
    if ((ex = parse_node(cmd, argv[0], false, node)) != EX_OK ||
        (ex = parse_object(cmd, argv[1], argv[2], index, sub)) != EX_OK)
        return ex;
    return parse_type(cmd, argv[3], t);
}

static int sdo_open(const opts *o, hx_sdo_client *c, uint8_t node)
{
    hx_sdo_client_config cfg = hx_sdo_client_default_config(node);
    cfg.timeout_ms = o->timeout_ms;
    if (hx_sdo_client_init(c, &cfg) != HX_OK) {
        msg("node %u: cannot set up the SDO client", node);
        return EX_FAIL;
    }
    const hx_can_filter f = {cfg.cob_id_s2c, HX_CAN_SFF_MASK, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR};
    return bus_open(o, &f, 1);
}

static int cmd_read(const opts *o, int argc, char **argv)
{
    uint8_t node, sub;
    uint16_t index;
    hxco_type t;
    int ex;

    if (argc != 4)
        return usage_error("read ", "read takes NODE INDEX SUB TYPE (%d argument%s given)", argc,
                           argc == 1 ? "" : "s");
    if ((ex = parse_target("read ", argv, &node, &index, &sub, &t)) != EX_OK)
        return ex;

    hx_sdo_client c;
    if ((ex = sdo_open(o, &c, node)) != EX_OK)
        return ex;
    hx_sdo_client_upload(&c, index, sub, upload_buf, sizeof upload_buf);
    int bus_err;
    int rc = sdo_run(&c, o->timeout_ms, &bus_err);
    int ex_close = bus_close(o);
    if (rc != HX_OK || bus_err != 0)
        return sdo_failure(o, &c, "read", rc, bus_err);

    hx_sdo_client_result r;
    hx_sdo_client_result_get(&c, &r);
    size_t len = r.size;
    /* A server may answer an expedited upload with 4 bytes and no size:
     * then the low bytes are the value, whatever its width. */
    if (hxco_type_size(t) != 0 && hxco_type_size(t) < 4 && !r.size_indicated && len == 4)
        len = hxco_type_size(t);
    static char text[4 * UPLOAD_MAX + 64];
    if (hxco_value_format(t, upload_buf, len, o->machine, text, sizeof text) != 0) {
        msg("node %u: read 0x%04x:%02x as %s: %s", node, index, sub, hxco_type_name(t), text);
        return EX_FAIL;
    }
    printf("%s\n", text);
    return ex_close;
}

static int cmd_write(const opts *o, int argc, char **argv)
{
    uint8_t node, sub;
    uint16_t index;
    hxco_type t;
    int ex;

    if (argc != 5)
        return usage_error("write ", "write takes NODE INDEX SUB TYPE VALUE (%d argument%s given)",
                           argc, argc == 1 ? "" : "s");
    if ((ex = parse_target("write ", argv, &node, &index, &sub, &t)) != EX_OK)
        return ex;
    size_t len;
    hxco_perr pe = hxco_value_encode(t, argv[4], upload_buf, sizeof upload_buf, &len);
    if (pe != HXCO_POK) {
        if (pe == HXCO_PRANGE)
            return usage_error("write ", "value '%s' out of range for %s (%s)", argv[4],
                               hxco_type_name(t), hxco_type_range(t));
        if (pe == HXCO_PSYNTAX && t == HXCO_HEX)
            return usage_error("write ", "value '%s' is not hex bytes (digit pairs like 01 a0)",
                               argv[4]);
        return usage_error("write ", "invalid value '%s' for %s: %s", argv[4], hxco_type_name(t),
                           hxco_perr_str(pe));
    }

    hx_sdo_client c;
    if ((ex = sdo_open(o, &c, node)) != EX_OK)
        return ex;
    hx_sdo_client_download(&c, index, sub, upload_buf, len);
    int bus_err;
    int rc = sdo_run(&c, o->timeout_ms, &bus_err);
    int ex_close = bus_close(o);
    if (rc != HX_OK || bus_err != 0)
        return sdo_failure(o, &c, "write", rc, bus_err);
    return ex_close;
}

/* ---- NMT --------------------------------------------------------------- */

static const struct {
    const char *name;
    hx_nmt_command cmd;
} nmt_names[] = {
    {"start", HX_NMT_CMD_START},           {"stop", HX_NMT_CMD_STOP},
    {"preop", HX_NMT_CMD_ENTER_PREOP},     {"reset-node", HX_NMT_CMD_RESET_NODE},
    {"reset-comm", HX_NMT_CMD_RESET_COMM},
};

static int cmd_nmt(const opts *o, int argc, char **argv)
{
    uint8_t node;
    int ex;

    if (argc != 2)
        return usage_error("nmt ", "nmt takes NODE|all CMD (%d argument%s given)", argc,
                           argc == 1 ? "" : "s");
    if ((ex = parse_node("nmt ", argv[0], true, &node)) != EX_OK)
        return ex;
    size_t i = 0;
    while (i < sizeof nmt_names / sizeof nmt_names[0] && strcmp(nmt_names[i].name, argv[1]) != 0)
        i++;
    if (i == sizeof nmt_names / sizeof nmt_names[0])
        return usage_error("nmt ",
                           "unknown NMT command '%s': expected start stop preop reset-node reset-comm",
                           argv[1]);
    hx_can_frame f;
    hx_nmt_encode(nmt_names[i].cmd, node, &f);
    /* We send only; a filter that passes nothing keeps the socket quiet. */
    if ((ex = bus_open(o, NULL, 0)) != EX_OK)
        return ex;
    hx_can_set_filters(&sc.dev, NULL, 0);
    int err = hx_can_send(&sc.dev, &f, SEND_TIMEOUT_US);
    if (err != 0) {
        hx_can_close(&sc.dev);
        return bus_error(o, err, "sending the NMT command");
    }
    return bus_close(o);
}

/* ---- scan -------------------------------------------------------------- */

static hx_sdo_client scan_clients[HX_CO_NODE_ID_MAX + 1];

typedef enum { SCAN_IDLE, SCAN_RUNNING, SCAN_DONE } scan_phase;

static int parse_range(const char *s, unsigned *from, unsigned *to)
{
    char a[16], b[16];
    const char *dash = strchr(s, '-');
    uint32_t x, y;
    if (dash == NULL) {
        if (hxco_parse_uint(s, HX_CO_NODE_ID_MAX, &x) != HXCO_POK || x < 1)
            return -1;
        *from = *to = x;
        return 0;
    }
    size_t la = (size_t)(dash - s), lb = strlen(dash + 1);
    if (la == 0 || la >= sizeof a || lb == 0 || lb >= sizeof b)
        return -1;
    memcpy(a, s, la);
    a[la] = '\0';
    memcpy(b, dash + 1, lb + 1);
    if (hxco_parse_uint(a, HX_CO_NODE_ID_MAX, &x) != HXCO_POK ||
        hxco_parse_uint(b, HX_CO_NODE_ID_MAX, &y) != HXCO_POK || x < 1 || y < x)
        return -1;
    *from = x;
    *to = y;
    return 0;
}

static const char *profile_text(uint32_t device_type, char *buf, size_t size)
{
    unsigned profile = device_type & 0xFFFFu;
    if (profile == 402)
        return "CiA 402 drive";
    if (profile == 0)
        return "no standard profile";
    snprintf(buf, size, "CiA %u profile", profile);
    return buf;
}

static int cmd_scan(const opts *o, int argc, char **argv)
{
    unsigned from = 1, to = HX_CO_NODE_ID_MAX;
    uint32_t parallel = HX_CO_NODE_ID_MAX;
    bool have_range = false;

    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "-p") == 0 || strcmp(argv[i], "--parallel") == 0) {
            if (i + 1 == argc || hxco_parse_uint(argv[i + 1], HX_CO_NODE_ID_MAX, &parallel) != HXCO_POK ||
                parallel == 0)
                return usage_error("scan ", "%s takes a count 1..127", argv[i]);
            i++;
        } else if (!have_range && parse_range(argv[i], &from, &to) == 0) {
            have_range = true;
        } else {
            return usage_error("scan ", "invalid argument '%s': expected FROM-TO (1..127, e.g. 1-6) or -p N",
                               argv[i]);
        }
    }
    uint32_t timeout_ms = o->timeout_given ? o->timeout_ms : DEFAULT_SCAN_TIMEOUT_MS;

    /* Every node's SDO response, 0x581..0x5FF. */
    const hx_can_filter f = {HX_CO_FC_SDO_S2C, 0x780u, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR};
    int ex = bus_open(o, &f, 1);
    if (ex != EX_OK)
        return ex;

    scan_phase phase[HX_CO_NODE_ID_MAX + 1] = {SCAN_IDLE};
    uint64_t deadline[HX_CO_NODE_ID_MAX + 1];
    int result[HX_CO_NODE_ID_MAX + 1];
    unsigned next = from, running = 0, done = 0, total = to - from + 1;
    int bus_err = 0;

    for (unsigned n = from; n <= to; n++) {
        hx_sdo_client_config cfg = hx_sdo_client_default_config((uint8_t)n);
        cfg.timeout_ms = timeout_ms;
        hx_sdo_client_init(&scan_clients[n], &cfg);
    }
    while (done < total && bus_err == 0) {
        while (next <= to && running < parallel) {
            hx_sdo_client_upload_value(&scan_clients[next], 0x1000, 0);
            phase[next++] = SCAN_RUNNING;
            running++;
        }
        uint64_t now = now_ns(), earliest = UINT64_MAX;
        for (unsigned n = from; n <= to && bus_err == 0; n++) {
            if (phase[n] != SCAN_RUNNING)
                continue;
            hx_can_frame tx;
            bool ready;
            int rc = hx_sdo_client_process(&scan_clients[n], now, &tx, &ready);
            if (ready) {
                bus_err = hx_can_send(&sc.dev, &tx, SEND_TIMEOUT_US);
                deadline[n] = now + (uint64_t)timeout_ms * 1000000u;
            }
            if (rc != HX_EBUSY) {
                phase[n] = SCAN_DONE;
                result[n] = rc;
                running--;
                done++;
            } else if (deadline[n] < earliest) {
                earliest = deadline[n];
            }
        }
        if (done == total || bus_err != 0 || (next <= to && running < parallel))
            continue;
        hx_can_frame rx;
        int64_t wait_us = earliest > now ? (int64_t)((earliest - now) / 1000u) + 1 : 0;
        int e = hx_can_recv(&sc.dev, &rx, NULL, wait_us);
        if (e == 0) {
            unsigned n = rx.id - HX_CO_FC_SDO_S2C;
            if (n >= from && n <= to && phase[n] == SCAN_RUNNING)
                hx_sdo_client_rx(&scan_clients[n], &rx);
        } else if (e != -EAGAIN) {
            bus_err = e;
        }
    }
    int ex_close = bus_close(o);
    if (bus_err != 0)
        return bus_error(o, bus_err, "scan");

    unsigned found = 0;
    for (unsigned n = from; n <= to; n++) {
        hx_sdo_client_result r;
        uint32_t dt;
        char buf[32];
        hx_sdo_client_result_get(&scan_clients[n], &r);
        if (result[n] == HX_ETIMEOUT)
            continue;
        found++;
        if (result[n] == HX_OK && hx_sdo_client_value_u32(&scan_clients[n], &dt) == HX_OK) {
            if (o->machine)
                printf("%u 0x%08lx %lu\n", n, (unsigned long)dt, (unsigned long)(dt & 0xFFFFu));
            else
                printf("node %3u: device type 0x%08lx, %s\n", n, (unsigned long)dt,
                       profile_text(dt, buf, sizeof buf));
        } else if (result[n] == HX_EPROTO) {
            if (o->machine)
                printf("%u abort 0x%08lx\n", n, (unsigned long)r.abort_code);
            else
                printf("node %3u: answers, but read 0x1000:00 aborted: 0x%08lx %s\n", n,
                       (unsigned long)r.abort_code, hx_sdo_abort_str(r.abort_code));
        } else {
            if (o->machine)
                printf("%u error %s\n", n, hx_status_str(result[n]));
            else
                printf("node %3u: answers, but not with a 4-byte device type (%s)\n", n,
                       hx_status_str(result[n]));
        }
    }
    if (!o->quiet)
        msg("scan %u-%u: %u node%s answered within %lu ms", from, to, found, found == 1 ? "" : "s",
            (unsigned long)timeout_ms);
    if (found == 0) {
        if (o->quiet)
            msg("scan %u-%u: no node answered within %lu ms", from, to, (unsigned long)timeout_ms);
        return EX_TIMEOUT;
    }
    return ex_close;
}

/* ---- monitor ----------------------------------------------------------- */

/* SIGINT and SIGTERM set stop_signal.  They are blocked only around a look
 * at the flag and the ppoll() that follows, which lets them through
 * atomically, so one that comes just before a wait still ends it.  Anywhere
 * else they interrupt what runs: the handler has no SA_RESTART, so a write
 * blocked on a reader that stopped reading returns, and the loop looks at
 * the flag between frames, so a bus that never goes quiet cannot hold it. */
static volatile sig_atomic_t stop_signal;
static sigset_t stop_signals;

static void on_signal(int sig) { stop_signal = sig; }

/* ppoll() with the stop signals let through; once one has come, only a look
 * (no wait). */
static int wait_fds(struct pollfd *p, nfds_t n, const struct timespec *timeout)
{
    static const struct timespec now = {0, 0};
    sigset_t orig;
    sigprocmask(SIG_BLOCK, &stop_signals, &orig);
    int r = ppoll(p, n, stop_signal ? &now : timeout, &orig);
    int e = errno;
    sigprocmask(SIG_SETMASK, &orig, NULL);
    errno = e;
    return r;
}

/* The monitor's stdout is buffered here, not by stdio, so that nothing it
 * writes can keep a stop signal from ending it: each write first waits in
 * wait_fds() for the reader and then writes at most PIPE_BUF bytes, which a
 * pipe with room takes without blocking.  After the signal, what the reader
 * does not take at once is dropped: nobody may be reading (a full pipe). */
static char out_buf[8192];
static size_t out_len;
static int out_errno;     /* a write failed: nothing more is shown */
static bool out_dropped;  /* output dropped after a stop signal */

static void out_flush(void)
{
    size_t off = 0;
    while (off < out_len && out_errno == 0 && !out_dropped) {
        struct pollfd p = {STDOUT_FILENO, POLLOUT, 0};
        int r = wait_fds(&p, 1, NULL);
        if (r < 0 && errno == EINTR)
            continue; /* then a look */
        if (r < 0) {
            out_errno = errno;
        } else if (r == 0) {
            out_dropped = true; /* only a look after a stop signal times out */
        } else {
            size_t n = out_len - off < PIPE_BUF ? out_len - off : PIPE_BUF;
            ssize_t w = write(STDOUT_FILENO, out_buf + off, n);
            if (w > 0)
                off += (size_t)w;
            else if (w < 0 && errno != EINTR && errno != EAGAIN)
                out_errno = errno;
        }
    }
    out_len = 0;
}

static void out_printf(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void out_printf(const char *fmt, ...)
{
    /* A second try after emptying the buffer (a line is far shorter). */
    for (int i = 0; i < 2; i++) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(out_buf + out_len, sizeof out_buf - out_len, fmt, ap);
        va_end(ap);
        if (n >= 0 && (size_t)n < sizeof out_buf - out_len) {
            out_len += (size_t)n;
            return;
        }
        out_flush();
    }
}

/* After a stop signal, a message only if stderr takes it at once (it may be
 * the pipe nobody reads). */
static bool stderr_ready(void)
{
    struct pollfd p = {STDERR_FILENO, POLLOUT, 0};
    return !stop_signal || (poll(&p, 1, 0) == 1 && (p.revents & POLLOUT));
}

static void print_frame(const opts *o, hxco_style style, const hx_can_frame *f, uint64_t t0)
{
    char text[512];
    unsigned node;
    const char *kind = hxco_frame_kind(f, &node);
    hxco_frame_describe(f, style, text, sizeof text);
    if (o->machine) {
        out_printf("%" PRIu64 " 0x%03lx %u ", f->timestamp_ns, (unsigned long)f->id, f->dlc);
        if (f->dlc == 0 || (f->flags & HX_CAN_FLAG_RTR))
            out_printf("-");
        for (unsigned i = 0; i < f->dlc && !(f->flags & HX_CAN_FLAG_RTR); i++)
            out_printf("%02x", f->data[i]);
        out_printf(" %s %u\t%s\n", kind, node, text);
    } else {
        uint64_t dt = f->timestamp_ns > t0 ? f->timestamp_ns - t0 : 0;
        out_printf("%6" PRIu64 ".%06" PRIu64 "  ", dt / 1000000000u, dt / 1000u % 1000000u);
        if (style == HXCO_STYLE_DBC)
            out_printf("%s\n", text);
        else if (node != 0)
            out_printf("%-8s %-3u %s\n", kind, node, text);
        else
            out_printf("%-8s     %s\n", kind, text);
    }
}

static int cmd_monitor(const opts *o, int argc, char **argv)
{
    hxco_style style = HXCO_STYLE_PLAIN;
    uint32_t count = 0, duration_ms = 0;
    bool have_count = false, have_duration = false;

    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--dbc-like") == 0) {
            style = HXCO_STYLE_DBC;
        } else if (strcmp(a, "-n") == 0 || strcmp(a, "--count") == 0) {
            if (i + 1 == argc || hxco_parse_uint(argv[i + 1], UINT32_MAX, &count) != HXCO_POK || count == 0)
                return usage_error("monitor ", "%s takes a frame count >= 1", a);
            have_count = true;
            i++;
        } else if (strcmp(a, "--duration-ms") == 0) {
            if (i + 1 == argc || hxco_parse_uint(argv[i + 1], UINT32_MAX, &duration_ms) != HXCO_POK ||
                duration_ms == 0)
                return usage_error("monitor ", "%s takes milliseconds >= 1", a);
            have_duration = true;
            i++;
        } else {
            return usage_error("monitor ", "unknown monitor argument '%s'", a);
        }
    }

    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa); /* no SA_RESTART: see stop_signal */
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    int ex = bus_open(o, NULL, 0);
    if (ex != EX_OK)
        return ex;
    uint64_t t0 = now_ns();
    uint64_t end = have_duration ? t0 + (uint64_t)duration_ms * 1000000u : UINT64_MAX;
    uint32_t seen = 0;
    if (!o->quiet)
        msg("monitoring %s (Ctrl-C to stop)", o->iface);

    int bus_err = 0;
    uint64_t stop_ns = UINT64_MAX;
    while (bus_err == 0 && out_errno == 0 && !out_dropped && (!have_count || seen < count)) {
        hx_can_frame f;
        /* After a signal, what had arrived by then is still shown. */
        if (stop_signal && stop_ns == UINT64_MAX)
            stop_ns = now_ns();
        int e = hx_can_recv(&sc.dev, &f, NULL, 0);
        if (e == 0) {
            if (f.timestamp_ns > end || f.timestamp_ns > stop_ns)
                break;
            print_frame(o, style, &f, t0);
            seen++;
            continue;
        }
        if (e != -EAGAIN) {
            bus_err = e;
            break;
        }
        out_flush();
        uint64_t now = now_ns();
        if (now >= end || stop_ns != UINT64_MAX)
            break;
        struct pollfd p = {hx_can_socketcan_fd(&sc), POLLIN, 0};
        struct timespec ts, *tsp = NULL;
        if (end != UINT64_MAX) {
            uint64_t left = end - now;
            ts.tv_sec = (time_t)(left / 1000000000u);
            ts.tv_nsec = (long)(left % 1000000000u);
            tsp = &ts;
        }
        if (wait_fds(&p, 1, tsp) < 0 && errno != EINTR) {
            bus_err = -errno;
            break;
        }
    }
    out_flush();
    bool say = stderr_ready();
    hx_can_stats st;
    if (say && hx_can_get_stats(&sc.dev, &st) == 0 && st.rx_overflows > 0)
        msg("%s: %llu frames lost (receive queue overflow)", o->iface,
            (unsigned long long)st.rx_overflows);
    hx_can_close(&sc.dev);
    if (bus_err != 0) {
        if (say)
            bus_error(o, bus_err, "receiving");
        return EX_BUS;
    }
    if (out_errno != 0) {
        if (say)
            msg("standard output: cannot write the frames: %s", strerror(out_errno));
        return EX_FAIL;
    }
    if (say && out_dropped)
        msg("%lu frame%s; nobody was reading standard output when %s came: what was not yet "
            "written was dropped",
            (unsigned long)seen, seen == 1 ? "" : "s", stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
    else if (say && !o->quiet)
        msg("%lu frame%s", (unsigned long)seen, seen == 1 ? "" : "s");
    return EX_OK;
}

/* ---- main -------------------------------------------------------------- */

int main(int argc, char **argv)
{
    opts o = {NULL, DEFAULT_SDO_TIMEOUT_MS, false, false, false};
    int i = 1;

    o.iface = getenv("HX_CO_IFACE");
    if (o.iface == NULL || o.iface[0] == '\0')
        o.iface = DEFAULT_IFACE;
    for (; i < argc && argv[i][0] == '-'; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            return help(help_top);
        } else if (strcmp(a, "-i") == 0 || strcmp(a, "--iface") == 0) {
            if (++i == argc)
                return usage_error(NULL, "%s needs an interface name", a);
            o.iface = argv[i];
        } else if (strcmp(a, "-t") == 0 || strcmp(a, "--timeout") == 0) {
            if (++i == argc || hxco_parse_uint(argv[i], 60000, &o.timeout_ms) != HXCO_POK ||
                o.timeout_ms == 0)
                return usage_error(NULL, "%s takes milliseconds, 1..60000", a);
            o.timeout_given = true;
        } else if (strcmp(a, "-m") == 0 || strcmp(a, "--machine") == 0) {
            o.machine = true;
        } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            o.quiet = true;
        } else {
            return usage_error(NULL, "unknown option '%s'", a);
        }
    }
    if (i == argc)
        return usage_error(NULL, "no command given (nmt, read, write, scan, monitor)");
    if (strlen(o.iface) > HX_CAN_NAME_MAX)
        return usage_error(NULL, "interface name '%s' is longer than %u characters", o.iface,
                           HX_CAN_NAME_MAX);

    const char *cmd = argv[i++];
    int cargc = argc - i;
    char **cargv = argv + i;
    if (strcmp(cmd, "help") == 0) {
        const char *h = cargc > 0 ? command_help(cargv[0]) : help_top;
        if (h == NULL)
            return usage_error(NULL, "no command '%s'", cargv[0]);
        return help(h);
    }
    const char *h = command_help(cmd);
    if (h == NULL)
        return usage_error(NULL, "unknown command '%s' (nmt, read, write, scan, monitor)", cmd);
    /* A lone -h/--help is help, but "-5" is a value for write. */
    if (wants_help(cargc, cargv))
        return help(h);
    if (strcmp(cmd, "nmt") == 0)
        return delivered(cmd_nmt(&o, cargc, cargv), "the answer");
    if (strcmp(cmd, "read") == 0)
        return delivered(cmd_read(&o, cargc, cargv), "the answer");
    if (strcmp(cmd, "write") == 0)
        return delivered(cmd_write(&o, cargc, cargv), "the answer");
    if (strcmp(cmd, "scan") == 0)
        return delivered(cmd_scan(&o, cargc, cargv), "the answer");
    /* the monitor checks its output as it goes (it must also stop on a
     * reader that has gone away) */
    return cmd_monitor(&o, cargc, cargv);
}
