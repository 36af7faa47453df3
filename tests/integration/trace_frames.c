/*
 * trace_frames: puts a fixed sequence of drive-bus frames on a CAN interface,
 * every one encoded by lib/ (co_nmt, co_sync, co_pdo with co_boot's default
 * layout for drives 1..6, co_emcy) and sent through the SocketCAN driver, for
 * tests/integration/dbc_trace_check.sh to record and decode with the DBC.
 *
 *     trace_frames IFACE
 *
 * The raw values are chosen here; the physical values they must decode to
 * are worked out by hand in dbc_trace_check.sh.  Each frame is flushed
 * before the next is sent, so they reach the bus in this order (the
 * driver's TX queue would otherwise reorder by priority when the interface
 * is busy).  Prints "trace_frames: N frames sent"; status 1 on an error.
 */
#include "hexavis/co_boot.h"
#include "hexavis/co_emcy.h"
#include "hexavis/co_nmt.h"
#include "hexavis/co_pdo.h"
#include "hexavis/co_sync.h"
#include "hexavis/drivers/can_socketcan.h"
#include "hexavis/status.h"

#include <stdio.h>
#include <string.h>

#define DRIVES 6

static hx_can_socketcan sc;
static const char *ifname;
static int sent, errors;

static void put(int rc, const hx_can_frame *f)
{
    char msg[200];
    if (rc != HX_OK) {
        printf("trace_frames: encoding 0x%03X failed: %d\n", (unsigned)f->id, rc);
        errors++;
        return;
    }
    int err = hx_can_send(&sc.dev, f, 1000000);
    if (err == 0)
        err = hx_can_flush(&sc.dev, 1000000);
    if (err != 0) {
        printf("trace_frames: sending 0x%03X: %s\n", (unsigned)f->id,
               hx_can_socketcan_strerror(err, ifname, msg, sizeof msg));
        errors++;
        return;
    }
    sent++;
}

static void nmt(hx_nmt_command cmd, uint8_t id)
{
    hx_can_frame f;
    put(hx_nmt_encode(cmd, id, &f), &f);
}

static void heartbeat(uint8_t id, hx_nmt_state st)
{
    hx_can_frame f;
    put(hx_nmt_heartbeat_encode(id, st, &f), &f);
}

static void sync_frame(hx_sync *s, uint64_t t_ns)
{
    hx_can_frame f;
    put(hx_sync_process(s, t_ns, &f) ? HX_OK : HX_EINVAL, &f);
}

static void pdo(uint8_t id, size_t which, const int64_t *values)
{
    hx_boot_config bc = hx_boot_default_config(id);
    hx_can_frame f;
    put(hx_pdo_frame_pack(bc.pdos[which].cob_id, &bc.pdos[which].map, values, &f), &f);
}

static void emcy(uint8_t id, uint16_t code, uint8_t reg, const uint8_t *vendor)
{
    hx_can_frame f;
    put(hx_emcy_encode(id, code, reg, vendor, &f), &f);
}

static void usage(FILE *to)
{
    fputs("usage: trace_frames [IFACE]\n"
          "Sends a fixed sequence of drive-bus frames (NMT, heartbeats, SYNC, the\n"
          "PDOs of drives 1..6, EMCYs), each encoded by lib/, on IFACE (default\n"
          "vcan0), for tests/integration/dbc_trace_check.sh to decode with the DBC.\n"
          "Prints \"trace_frames: N frames sent\"; status 1 on an error, 2 on a\n"
          "usage error.\n",
          to);
}

int main(int argc, char **argv)
{
    /* Per drive 1..6: controlword, target torque (per mille); target
     * position (increments); statusword, position actual, torque actual. */
    static const int64_t rpdo1[DRIVES][2] = {
        { 0x000F, 1000 }, { 0x0006, -1000 }, { 0x0007, 250 },
        { 0x000F, -250 }, { 0x0080, 0 }, { 0x001F, 32767 },
    };
    static const int64_t rpdo2[DRIVES][1] = {
        { 163840 }, { -163840 }, { 81920 }, { -40960 }, { 0 }, { 2147483647 },
    };
    static const int64_t tpdo1[DRIVES][3] = {
        { 0x0237, 40960, 500 }, { 0x0250, -22756, -1 }, { 0x0231, 36409, 1 },
        { 0x0233, 455, -32768 }, { 0x0218, -2147483647 - 1, 1234 }, { 0x1237, 1, 0 },
    };
    static const uint8_t vendor[HX_EMCY_VENDOR_BYTES] = { 1, 2, 3, 4, 5 };

    /* Anything starting with '-' is an option, so that a mistyped one is not
     * taken for an interface name. */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        }
        if (argv[i][0] == '-' || i > 1) {
            fprintf(stderr, "trace_frames: %s '%s' (see --help)\n",
                    argv[i][0] == '-' ? "unknown option" : "unexpected argument", argv[i]);
            return 2;
        }
    }
    ifname = argc > 1 ? argv[1] : "vcan0";
    hx_can_socketcan_init(&sc, NULL);
    int err = hx_can_open(&sc.dev, ifname);
    if (err != 0) {
        char msg[200];
        printf("trace_frames: %s\n", hx_can_socketcan_strerror(err, ifname, msg, sizeof msg));
        return 1;
    }
    hx_sync_config scfg = hx_sync_default_config();
    hx_sync s;
    hx_sync_init(&s, &scfg);
    hx_sync_start(&s, 0);

    nmt(HX_NMT_CMD_RESET_COMM, HX_NMT_NODE_ALL);
    for (uint8_t n = 1; n <= DRIVES; n++)
        heartbeat(n, HX_NMT_STATE_BOOTUP);
    for (uint8_t n = 1; n <= DRIVES; n++)
        heartbeat(n, HX_NMT_STATE_PREOPERATIONAL);
    nmt(HX_NMT_CMD_START, HX_NMT_NODE_ALL);
    for (uint8_t n = 1; n <= DRIVES; n++)
        heartbeat(n, HX_NMT_STATE_OPERATIONAL);
    sync_frame(&s, 0);
    for (uint8_t n = 1; n <= DRIVES; n++)
        pdo(n, HX_BOOT_PDO_RPDO1, rpdo1[n - 1]);
    for (uint8_t n = 1; n <= DRIVES; n++)
        pdo(n, HX_BOOT_PDO_RPDO2, rpdo2[n - 1]);
    for (uint8_t n = 1; n <= DRIVES; n++)
        pdo(n, HX_BOOT_PDO_TPDO1, tpdo1[n - 1]);
    sync_frame(&s, 1000000);
    emcy(1, 0x8611, 0x21, vendor);
    emcy(2, 0x2310, 0x03, NULL);
    emcy(6, 0xFF00, 0x81, vendor);
    emcy(1, 0x0000, 0x00, NULL);
    nmt(HX_NMT_CMD_STOP, 3);
    heartbeat(3, HX_NMT_STATE_STOPPED);
    nmt(HX_NMT_CMD_ENTER_PREOP, 4);
    heartbeat(4, HX_NMT_STATE_PREOPERATIONAL);
    nmt(HX_NMT_CMD_RESET_NODE, 5);
    heartbeat(5, HX_NMT_STATE_BOOTUP);

    hx_can_close(&sc.dev);
    printf("trace_frames: %d frames sent\n", sent);
    return errors == 0 ? 0 : 1;
}
