/*
 * co_master_check: the hexavis CANopen master (co_nmt, co_sdo, co_hb,
 * co_emcy, co_boot's PDO layout, over the SocketCAN driver) against an
 * independent CANopen slave: tests/integration/canopen_peer.py, the PyPI
 * canopen package serving sim/hexavis-drive.eds.
 *
 *     co_master_check IFACE NODE OTHER_NODE UNSERVED_NODE EXPECT...
 *
 * NODE and OTHER_NODE are served by the peer, UNSERVED_NODE by nobody.
 * EXPECT gives the EDS's values, which tests/integration/canopen_check.sh
 * reads from the EDS itself: "u32:1000:00=0x00020192" or
 * "str:1008:00=hexavis virtual drive"; needed are 1000:00, 1018:01..04,
 * 1008:00 and 1017:00.  Start-up is synchronised by repeating NMT reset
 * communication until both nodes answer with their boot-up.  Each check
 * prints a PASS or FAIL line; the last line is "canopen: N passed, M failed"
 * and the status is 1 if anything failed.  The bus must carry nothing but
 * the peer and this program.
 */
#include "hexavis/co_boot.h"
#include "hexavis/co_emcy.h"
#include "hexavis/co_hb.h"
#include "hexavis/co_nmt.h"
#include "hexavis/co_pdo.h"
#include "hexavis/co_sdo.h"
#include "hexavis/drivers/can_socketcan.h"
#include "hexavis/drivers/clock_posix.h"
#include "hexavis/status.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define MS 1000000ull
#define HB_TIMEOUT_MS 300u  /* consumer time: 3 periods of the 100 ms producer */
#define SDO_TIMEOUT_MS 300u  /* to the unserved node, where the timeout is checked */
#define SDO_PEER_TIMEOUT_MS 2000u /* to the peer: only bounds a failure (Python in an emulated guest) */
#define PUMP_US 10000       /* longest wait for a frame before process() runs again */

static int passed, failed;

static void check(int ok, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("%s ", ok ? "PASS" : "FAIL");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    fflush(stdout);
    if (ok)
        passed++;
    else
        failed++;
}

static uint64_t now(void)
{
    uint64_t t = 0;
    hx_clock_now_ns(hx_clock_posix(), &t);
    return t;
}

static double ms_since(uint64_t t0) { return (double)(now() - t0) / 1e6; }

/* ---- expectations from the EDS ---------------------------------------- */

typedef struct expect {
    uint16_t index;
    uint8_t sub;
    int is_str;
    uint32_t u32;
    const char *str;
} expect;

static expect expects[16];
static size_t n_expects;

static int parse_expect(const char *arg)
{
    expect e;
    char kind[4];
    unsigned idx, sub;
    int off = 0;
    memset(&e, 0, sizeof e);
    if (sscanf(arg, "%3[a-z0-9]:%4x:%2x=%n", kind, &idx, &sub, &off) != 3 || off == 0 ||
        n_expects == sizeof expects / sizeof expects[0])
        return -1;
    e.index = (uint16_t)idx;
    e.sub = (uint8_t)sub;
    if (strcmp(kind, "str") == 0) {
        e.is_str = 1;
        e.str = arg + off;
    } else if (strcmp(kind, "u32") == 0) {
        char *end;
        unsigned long v = strtoul(arg + off, &end, 0);
        if (*end != '\0' || v > 0xFFFFFFFFul)
            return -1;
        e.u32 = (uint32_t)v;
    } else {
        return -1;
    }
    expects[n_expects++] = e;
    return 0;
}

static const expect *find_expect(uint16_t index, uint8_t sub)
{
    for (size_t i = 0; i < n_expects; i++)
        if (expects[i].index == index && expects[i].sub == sub)
            return &expects[i];
    fprintf(stderr, "co_master_check: no expectation for %04X:%02X given\n", index, sub);
    exit(2);
}

/* ---- the bus, and everything received from it ------------------------- */

static const char *ifname;
static uint8_t node, other, unserved;
static hx_can_socketcan sc;
static hx_can *bus = &sc.dev;
static int raw = -1; /* second socket: injects bad frames, sees the master's */

static hx_hb_consumer hb;
static hx_hb_node hb_nodes[2];
static hx_hb_event events[1024];
static size_t n_events;

static hx_emcy_msg emcys[32];
static size_t n_emcys;
static int emcy_status[32]; /* hx_emcy_decode's result per EMCY frame */
static size_t n_emcy_frames;

/* Kept from the raw frames, apart from co_hb: the node's last heartbeat. */
static uint64_t last_hb_ns;
static uint64_t hb_ns[1024];
static unsigned hb_frames;
static uint64_t last_sdo_resp_ns;

static hx_sdo_client *active_sdo;

static void send_frame(const hx_can_frame *f)
{
    int err = hx_can_send(bus, f, 100000);
    if (err != 0) {
        char msg[200];
        printf("send 0x%03X failed: %s\n", (unsigned)f->id,
               hx_can_socketcan_strerror(err, ifname, msg, sizeof msg));
    }
}

static void dispatch(const hx_can_frame *f)
{
    hx_hb_consumer_rx(&hb, f);
    if (active_sdo != NULL)
        hx_sdo_client_rx(active_sdo, f);
    if (hx_emcy_is_emcy(f) && n_emcy_frames < sizeof emcy_status / sizeof emcy_status[0]) {
        hx_emcy_msg m;
        int rc = hx_emcy_decode(f, &m);
        emcy_status[n_emcy_frames++] = rc;
        if (rc == HX_OK && n_emcys < sizeof emcys / sizeof emcys[0])
            emcys[n_emcys++] = m;
    }
    if (f->flags == 0 && f->id == hx_co_cob_id(HX_CO_FC_HEARTBEAT, node) && f->dlc == 1 && f->data[0] != 0) {
        last_hb_ns = f->timestamp_ns;
        if (hb_frames < sizeof hb_ns / sizeof hb_ns[0])
            hb_ns[hb_frames++] = f->timestamp_ns;
    }
    if (f->flags == 0 && f->id == hx_co_cob_id(HX_CO_FC_SDO_S2C, node))
        last_sdo_resp_ns = f->timestamp_ns;
}

static void run_consumer(void)
{
    hx_hb_event ev;
    while (hx_hb_consumer_process(&hb, now(), &ev)) {
        if (n_events < sizeof events / sizeof events[0])
            events[n_events++] = ev;
        if (ev.kind != HX_HB_EVENT_BOOTUP && ev.kind != HX_HB_EVENT_FIRST_HEARD)
            printf("  heartbeat consumer: node %u %s, %s -> %s\n", ev.node_id,
                   hx_hb_event_str(ev.kind), hx_nmt_state_str(ev.prev_state),
                   hx_nmt_state_str(ev.state));
    }
}

/* Wait up to wait_us for frames (returning at the first), take every frame
 * queued, then run the heartbeat consumer. */
static void pump(int64_t wait_us)
{
    hx_can_frame f;
    int rc = hx_can_recv(bus, &f, NULL, wait_us < 0 ? 0 : wait_us);
    while (rc == 0) {
        dispatch(&f);
        rc = hx_can_recv(bus, &f, NULL, 0);
    }
    run_consumer();
}

/* The first consumer event at or after position *from matching kind and
 * node (and state unless HX_NMT_STATE_UNKNOWN), waiting at most bound_ms. */
static const hx_hb_event *wait_event(size_t from, hx_hb_event_kind kind, uint8_t id,
                                     hx_nmt_state state, uint32_t bound_ms)
{
    uint64_t end = now() + bound_ms * MS;
    for (;;) {
        for (size_t i = from; i < n_events; i++)
            if (events[i].kind == kind && events[i].node_id == id &&
                (state == HX_NMT_STATE_UNKNOWN || events[i].state == state))
                return &events[i];
        uint64_t t = now();
        if (t >= end)
            return NULL;
        pump(end - t < PUMP_US * 1000ull ? (int64_t)((end - t) / 1000u) : PUMP_US);
    }
}

static int raw_open(void)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0)
        return -1;
    /* Only the master's requests to the unserved node are read back. */
    struct can_filter flt = { hx_co_cob_id(HX_CO_FC_SDO_C2S, unserved), CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG };
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)if_nametoindex(ifname);
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, &flt, sizeof flt) != 0 ||
        bind(s, (struct sockaddr *)&addr, sizeof addr) != 0) {
        close(s);
        return -1;
    }
    return s;
}

static int raw_send(uint32_t id, uint8_t dlc, const uint8_t *data)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = id;
    cf.len = dlc;
    memcpy(cf.data, data, dlc);
    return write(raw, &cf, sizeof cf) == (ssize_t)sizeof cf ? 0 : -1;
}

/* Next frame the raw socket sees (the master's to the unserved node), 1 s. */
static int raw_recv(struct can_frame *cf)
{
    struct pollfd p = { raw, POLLIN, 0 };
    if (poll(&p, 1, 1000) != 1)
        return -1;
    return read(raw, cf, sizeof *cf) == (ssize_t)sizeof *cf ? 0 : -1;
}

static void raw_drain(void)
{
    struct can_frame cf;
    struct pollfd p = { raw, POLLIN, 0 };
    while (poll(&p, 1, 0) == 1 && read(raw, &cf, sizeof cf) > 0) {
    }
}

static int frame_is(const struct can_frame *cf, uint32_t id, const uint8_t want[8])
{
    return cf->can_id == id && cf->len == 8 && memcmp(cf->data, want, 8) == 0;
}

static void hex8(const uint8_t *d, char *out)
{
    for (int i = 0; i < 8; i++)
        sprintf(out + 3 * i, "%02X ", d[i]);
    out[23] = '\0';
}

/* ---- SDO ---------------------------------------------------------------- */

static hx_sdo_client sdo, sdo_other, sdo_none;

static int sdo_init(hx_sdo_client *c, uint8_t id, uint32_t timeout_ms)
{
    hx_sdo_client_config cfg = hx_sdo_client_default_config(id);
    cfg.timeout_ms = timeout_ms;
    return hx_sdo_client_init(c, &cfg);
}

/* Drive the started transfer to its end. */
static int sdo_finish(hx_sdo_client *c, hx_sdo_client_result *res)
{
    hx_can_frame tx;
    bool ready;
    int rc;
    active_sdo = c;
    for (;;) {
        rc = hx_sdo_client_process(c, now(), &tx, &ready);
        if (ready)
            send_frame(&tx);
        if (rc != HX_EBUSY)
            break;
        pump(PUMP_US);
    }
    active_sdo = NULL;
    hx_sdo_client_result_get(c, res);
    return rc;
}

/* What a failed transfer means, for a person. */
static const char *sdo_describe(const hx_sdo_client *c, const hx_sdo_client_result *r, int rc)
{
    static char buf[300];
    if (rc == HX_OK) {
        snprintf(buf, sizeof buf, "ok, %zu bytes", r->size);
    } else if (rc == HX_ETIMEOUT) {
        snprintf(buf, sizeof buf,
                 "node %u: no SDO response for %04X:%02X within %u ms (sent abort 0x%08lX: %s)",
                 c->cfg.node_id, r->index, r->subindex, (unsigned)c->cfg.timeout_ms,
                 (unsigned long)r->abort_code, hx_sdo_abort_str(r->abort_code));
    } else if (r->origin == HX_SDO_ORIGIN_SERVER) {
        snprintf(buf, sizeof buf, "node %u aborted %04X:%02X: 0x%08lX %s", c->cfg.node_id,
                 r->index, r->subindex, (unsigned long)r->abort_code,
                 hx_sdo_abort_str(r->abort_code));
    } else if (r->origin == HX_SDO_ORIGIN_CLIENT) {
        snprintf(buf, sizeof buf,
                 "node %u: protocol error on %04X:%02X (status %d), the master aborted with 0x%08lX: %s",
                 c->cfg.node_id, r->index, r->subindex, rc, (unsigned long)r->abort_code,
                 hx_sdo_abort_str(r->abort_code));
    } else {
        snprintf(buf, sizeof buf, "node %u: %04X:%02X failed with status %d", c->cfg.node_id,
                 r->index, r->subindex, rc);
    }
    return buf;
}

/* Sees through a transfer whose start call returned rc; res gets the
 * client's result either way. */
static int sdo_complete(hx_sdo_client *c, int rc, hx_sdo_client_result *res)
{
    if (rc != HX_OK) {
        hx_sdo_client_result_get(c, res);
        return rc;
    }
    return sdo_finish(c, res);
}

static int upload_u32(hx_sdo_client *c, uint16_t index, uint8_t sub, uint32_t *v,
                      hx_sdo_client_result *res)
{
    int rc = sdo_complete(c, hx_sdo_client_upload_value(c, index, sub), res);
    return rc == HX_OK ? hx_sdo_client_value_u32(c, v) : rc;
}

static int upload_u16(hx_sdo_client *c, uint16_t index, uint8_t sub, uint16_t *v,
                      hx_sdo_client_result *res)
{
    int rc = sdo_complete(c, hx_sdo_client_upload_value(c, index, sub), res);
    return rc == HX_OK ? hx_sdo_client_value_u16(c, v) : rc;
}

static int upload_u8(hx_sdo_client *c, uint16_t index, uint8_t sub, uint8_t *v,
                     hx_sdo_client_result *res)
{
    int rc = sdo_complete(c, hx_sdo_client_upload_value(c, index, sub), res);
    return rc == HX_OK ? hx_sdo_client_value_u8(c, v) : rc;
}

static int download(hx_sdo_client *c, uint16_t index, uint8_t sub, const void *data, size_t n,
                    hx_sdo_client_result *res)
{
    return sdo_complete(c, hx_sdo_client_download(c, index, sub, data, n), res);
}

static int download_u16(hx_sdo_client *c, uint16_t index, uint8_t sub, uint16_t v,
                        hx_sdo_client_result *res)
{
    return sdo_complete(c, hx_sdo_client_download_u16(c, index, sub, v), res);
}

/* ---- the checks ----------------------------------------------------------- */

static void send_nmt(hx_nmt_command cmd, uint8_t id)
{
    hx_can_frame f;
    hx_nmt_encode(cmd, id, &f);
    send_frame(&f);
}

static int booted_since(uint8_t id, uint64_t t0)
{
    for (size_t i = 0; i < n_events; i++)
        if ((events[i].kind == HX_HB_EVENT_FIRST_HEARD || events[i].kind == HX_HB_EVENT_BOOTUP) &&
            events[i].node_id == id && events[i].state == HX_NMT_STATE_BOOTUP &&
            events[i].time_ns >= t0)
            return 1;
    return 0;
}

/* NMT reset communication to every node, repeated every 500 ms (at most 40
 * times) until both served nodes have sent a boot-up: the peer may still be
 * starting when this program does. */
static int check_bootup(void)
{
    uint64_t t0 = now();
    hx_hb_consumer_start(&hb, t0);
    int resets = 0, up = 0;
    while (!up && resets < 40) {
        send_nmt(HX_NMT_CMD_RESET_COMM, HX_NMT_NODE_ALL);
        resets++;
        uint64_t end = now() + 500 * MS;
        while (!(up = booted_since(node, t0) && booted_since(other, t0)) && now() < end)
            pump(PUMP_US);
    }
    check(up, "NMT reset communication: boot-up of nodes %u and %u after %d reset(s), %.0f ms",
          node, other, resets, ms_since(t0));
    hx_hb_node_state mon;
    hx_nmt_state st;
    hx_hb_consumer_node(&hb, node, &mon, &st);
    check(mon == HX_HB_NODE_BOOTED && st == HX_NMT_STATE_BOOTUP,
          "heartbeat consumer: node %u booted (monitoring %d, state %s)", node, mon,
          hx_nmt_state_str(st));
    return up;
}

static void check_identity(void)
{
    static const struct { uint16_t index; uint8_t sub; const char *what; } objs[] = {
        { 0x1000, 0, "device type" }, { 0x1018, 1, "vendor-ID" }, { 0x1018, 2, "product code" },
        { 0x1018, 3, "revision number" }, { 0x1018, 4, "serial number" },
    };
    for (size_t i = 0; i < sizeof objs / sizeof objs[0]; i++) {
        const expect *e = find_expect(objs[i].index, objs[i].sub);
        hx_sdo_client_result r;
        uint32_t v = 0;
        int rc = upload_u32(&sdo, objs[i].index, objs[i].sub, &v, &r);
        check(rc == HX_OK && v == e->u32 && r.size_indicated && r.size == 4,
              "expedited upload %04X:%02X %s = 0x%08lX (EDS 0x%08lX; %s)", objs[i].index,
              objs[i].sub, objs[i].what, (unsigned long)v, (unsigned long)e->u32,
              sdo_describe(&sdo, &r, rc));
    }
    const expect *e = find_expect(0x1000, 0);
    hx_sdo_client_result r;
    uint32_t v = 0;
    int rc = upload_u32(&sdo_other, 0x1000, 0, &v, &r);
    check(rc == HX_OK && v == e->u32, "node %u answers too: 1000:00 = 0x%08lX (%s)", other,
          (unsigned long)v, sdo_describe(&sdo_other, &r, rc));
}

static void check_device_name(void)
{
    const expect *e = find_expect(0x1008, 0);
    char buf[64];
    hx_sdo_client_result r;
    memset(buf, 0, sizeof buf);
    int rc = hx_sdo_client_upload(&sdo, 0x1008, 0, buf, sizeof buf - 1);
    if (rc == HX_OK)
        rc = sdo_finish(&sdo, &r);
    else
        hx_sdo_client_result_get(&sdo, &r);
    size_t n = strlen(e->str);
    check(rc == HX_OK && r.size == n && memcmp(buf, e->str, n) == 0 && r.size_indicated &&
              r.indicated_size == n,
          "segmented upload 1008:00 = \"%s\" (%zu bytes, EDS \"%s\"; %s)", buf, r.size, e->str,
          sdo_describe(&sdo, &r, rc));
}

/* The peer's PDO defaults (the EDS's) against the layout co_boot maps. */
static void check_pdo_layout(void)
{
    hx_boot_config bc = hx_boot_default_config(node);
    for (size_t p = 0; p < bc.n_pdos; p++) {
        const hx_pdo_param *pdo = &bc.pdos[p];
        int tpdo = pdo->dir == HX_PDO_TPDO;
        uint16_t comm = (uint16_t)((tpdo ? 0x1800u : 0x1400u) + pdo->num - 1u);
        uint16_t map = (uint16_t)(comm + 0x200u);
        hx_sdo_client_result r;
        uint32_t cob = 0;
        uint8_t ttype = 0, count = 0;
        int ok = upload_u32(&sdo, comm, 1, &cob, &r) == HX_OK;
        int enabled = ok && (cob & HX_CO_COBID_INVALID) == 0;
        ok = ok && enabled == (int)pdo->enabled;
        if (ok && pdo->enabled) {
            ok = (cob & HX_CAN_SFF_MASK) == (pdo->cob_id & HX_CAN_SFF_MASK) &&
                 upload_u8(&sdo, comm, 2, &ttype, &r) == HX_OK &&
                 ttype == pdo->transmission_type &&
                 upload_u8(&sdo, map, 0, &count, &r) == HX_OK && count == pdo->map.count;
            for (uint8_t i = 0; ok && i < pdo->map.count; i++) {
                uint32_t word = 0;
                ok = upload_u32(&sdo, map, (uint8_t)(i + 1u), &word, &r) == HX_OK &&
                     word == hx_pdo_entry_word(&pdo->map.entry[i]);
            }
        }
        if (pdo->enabled)
            check(ok, "EDS default %cPDO%u (%04X/%04X): COB-ID 0x%08lX, type %u, %u entries %s co_boot's layout",
                  tpdo ? 'T' : 'R', pdo->num, comm, map, (unsigned long)cob, ttype, count,
                  ok ? "match" : "differ from");
        else
            check(ok, "EDS default %cPDO%u (%04X): COB-ID 0x%08lX, %s as in co_boot's layout",
                  tpdo ? 'T' : 'R', pdo->num, comm, (unsigned long)cob,
                  enabled ? "enabled, not disabled" : "disabled");
    }
}

static void check_heartbeat_producer(void)
{
    hx_sdo_client_result r;
    size_t mark = n_events;
    int rc = download_u16(&sdo, 0x1017, 0, 100, &r);
    check(rc == HX_OK && r.size == 2, "expedited download 1017:00 = 100 ms (%s)",
          sdo_describe(&sdo, &r, rc));
    uint16_t v = 0;
    rc = upload_u16(&sdo, 0x1017, 0, &v, &r);
    check(rc == HX_OK && v == 100, "1017:00 reads back %u (%s)", v, sdo_describe(&sdo, &r, rc));
    const hx_hb_event *ev = wait_event(mark, HX_HB_EVENT_STATE_CHANGE, node,
                                       HX_NMT_STATE_PREOPERATIONAL, 1000);
    check(ev != NULL, "heartbeat consumer: node %u heartbeats in state pre-operational", node);
    /* The producer's period: 5 intervals, loosely (a unit slip would be 10x). */
    unsigned n0 = hb_frames;
    uint64_t end = now() + 2000 * MS;
    while (hb_frames < n0 + 6 && now() < end)
        pump(PUMP_US);
    double period_ms = hb_frames >= n0 + 6 ? (double)(hb_ns[n0 + 5] - hb_ns[n0]) / 5e6 : 0.0;
    check(period_ms > 60.0 && period_ms < 160.0, "heartbeat period %.1f ms (0x1017 = 100 ms)",
          period_ms);
}

static void check_test_buffer(void)
{
    static const size_t sizes[] = { 37, 21 }; /* 5 segments + 2 bytes; 3 full segments */
    for (size_t k = 0; k < 2; k++) {
        uint8_t out[64], back[64];
        for (size_t i = 0; i < sizes[k]; i++)
            out[i] = (uint8_t)(i * 37u + 11u + k * 101u);
        hx_sdo_client_result r;
        int rc = download(&sdo, 0x2000, 0, out, sizes[k], &r);
        check(rc == HX_OK && r.size == sizes[k], "segmented download of %zu bytes to 2000:00 (%s)",
              sizes[k], sdo_describe(&sdo, &r, rc));
        memset(back, 0xAA, sizeof back);
        rc = hx_sdo_client_upload(&sdo, 0x2000, 0, back, sizeof back);
        if (rc == HX_OK)
            rc = sdo_finish(&sdo, &r);
        else
            hx_sdo_client_result_get(&sdo, &r);
        check(rc == HX_OK && r.size == sizes[k] && memcmp(back, out, sizes[k]) == 0,
              "2000:00 reads back %zu bytes, %s (%s)", r.size,
              memcmp(back, out, sizes[k]) == 0 ? "byte-identical" : "DIFFERENT",
              sdo_describe(&sdo, &r, rc));
    }
}

static void check_nmt_start(void)
{
    size_t mark = n_events;
    send_nmt(HX_NMT_CMD_START, node);
    const hx_hb_event *ev = wait_event(mark, HX_HB_EVENT_STATE_CHANGE, node,
                                       HX_NMT_STATE_OPERATIONAL, 1000);
    check(ev != NULL && ev->prev_state == HX_NMT_STATE_PREOPERATIONAL,
          "NMT start: heartbeat consumer reports node %u pre-operational -> operational", node);
    hx_hb_node_state mon;
    hx_nmt_state st;
    hx_hb_consumer_node(&hb, node, &mon, &st);
    check(mon == HX_HB_NODE_ACTIVE && st == HX_NMT_STATE_OPERATIONAL,
          "node %u active and operational (monitoring %d, %s)", node, mon, hx_nmt_state_str(st));
}

static void check_bad_heartbeat(void)
{
    size_t mark = n_events;
    const uint8_t d[2] = { HX_NMT_STATE_OPERATIONAL, 0x00 };
    raw_send(hx_co_cob_id(HX_CO_FC_HEARTBEAT, node), 2, d);
    const hx_hb_event *ev = wait_event(mark, HX_HB_EVENT_BAD_FRAME, node, HX_NMT_STATE_UNKNOWN, 1000);
    check(ev != NULL && ev->bad_frames == 1,
          "heartbeat 0x%03X with DLC 2: consumer reports \"%s\" (%u frame), not a state",
          hx_co_cob_id(HX_CO_FC_HEARTBEAT, node), ev != NULL ? hx_hb_event_str(ev->kind) : "nothing",
          ev != NULL ? ev->bad_frames : 0);
    hx_hb_node_state mon;
    hx_nmt_state st;
    hx_hb_consumer_node(&hb, node, &mon, &st);
    check(mon == HX_HB_NODE_ACTIVE && st == HX_NMT_STATE_OPERATIONAL,
          "after the bad heartbeat node %u is still active, %s", node, hx_nmt_state_str(st));
    hx_can_frame f;
    hx_nmt_state s2;
    uint8_t id;
    hx_co_frame_init(&f, hx_co_cob_id(HX_CO_FC_HEARTBEAT, node), 2);
    f.data[0] = HX_NMT_STATE_OPERATIONAL;
    check(hx_nmt_heartbeat_decode(&f, &id, &s2) == HX_EPROTO,
          "hx_nmt_heartbeat_decode rejects DLC 2 with HX_EPROTO");
}

static void check_emcy(void)
{
    static const struct { uint16_t code; uint8_t reg; const char *text, *cls; } cases[] = {
        { 0x8611, 0x01, "following error", "monitoring" },
        { 0x0000, 0x00, "error reset or no error", "error reset or no error" },
    };
    for (size_t k = 0; k < 2; k++) {
        size_t mark = n_emcys;
        hx_sdo_client_result r;
        int rc = download_u16(&sdo, 0x2001, 0, cases[k].code, &r);
        check(rc == HX_OK, "download 2001:00 = 0x%04X (simulated error) (%s)", cases[k].code,
              sdo_describe(&sdo, &r, rc));
        uint64_t end = now() + 1000 * MS;
        while (n_emcys == mark && now() < end)
            pump(PUMP_US);
        const hx_emcy_msg *m = n_emcys > mark ? &emcys[mark] : NULL;
        const uint8_t vendor[5] = { 'H', 'X', node, 0, 0 };
        check(m != NULL && m->node_id == node && m->error_code == cases[k].code &&
                  m->error_register == cases[k].reg && memcmp(m->vendor, vendor, 5) == 0 &&
                  strcmp(hx_emcy_code_str(m->error_code), cases[k].text) == 0 &&
                  strcmp(hx_emcy_class_str(hx_emcy_code_class(m->error_code)), cases[k].cls) == 0,
              "EMCY from node %u: code 0x%04X \"%s\", class \"%s\", register 0x%02X",
              m != NULL ? m->node_id : 0, m != NULL ? m->error_code : 0,
              m != NULL ? hx_emcy_code_str(m->error_code) : "-",
              m != NULL ? hx_emcy_class_str(hx_emcy_code_class(m->error_code)) : "-",
              m != NULL ? m->error_register : 0);
        uint8_t reg = 0xFF;
        rc = upload_u8(&sdo, 0x1001, 0, &reg, &r);
        check(rc == HX_OK && reg == cases[k].reg, "1001:00 error register = 0x%02X (%s)", reg,
              sdo_describe(&sdo, &r, rc));
    }
    /* An EMCY with a wrong DLC is an error, not a message. */
    size_t mark = n_emcy_frames, good = n_emcys;
    const uint8_t d[4] = { 0x10, 0x23, 0x02, 0x00 };
    raw_send(hx_co_cob_id(HX_CO_FC_EMCY, node), 4, d);
    uint64_t end = now() + 1000 * MS;
    while (n_emcy_frames == mark && now() < end)
        pump(PUMP_US);
    check(n_emcy_frames > mark && emcy_status[mark] == HX_EPROTO && n_emcys == good,
          "EMCY 0x%03X with DLC 4: hx_emcy_decode gives HX_EPROTO (%d), no message",
          hx_co_cob_id(HX_CO_FC_EMCY, node), n_emcy_frames > mark ? emcy_status[mark] : 0);
}

static void check_aborts(void)
{
    static const struct { uint16_t index; uint8_t sub; int write; uint32_t code; const char *text; } cases[] = {
        { 0x5FFF, 0, 0, 0x06020000ul, "object does not exist in the object dictionary" },
        { 0x1018, 7, 0, 0x06090011ul, "sub-index does not exist" },
        { 0x1000, 0, 1, 0x06010002ul, "attempt to write a read only object" },
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        hx_sdo_client_result r;
        uint32_t v = 0;
        int rc;
        if (cases[k].write) {
            rc = hx_sdo_client_download_u32(&sdo, cases[k].index, cases[k].sub, 1);
            if (rc == HX_OK)
                rc = sdo_finish(&sdo, &r);
        } else {
            rc = upload_u32(&sdo, cases[k].index, cases[k].sub, &v, &r);
        }
        hx_sdo_client_result_get(&sdo, &r);
        check(rc == HX_EPROTO && r.origin == HX_SDO_ORIGIN_SERVER && r.abort_code == cases[k].code &&
                  strcmp(hx_sdo_abort_str(r.abort_code), cases[k].text) == 0,
              "%s %04X:%02X: %s", cases[k].write ? "download" : "upload", cases[k].index,
              cases[k].sub, sdo_describe(&sdo, &r, rc));
    }
}

static void check_heartbeat_timeout(void)
{
    int timeouts = 0;
    for (size_t i = 0; i < n_events; i++)
        timeouts += events[i].kind == HX_HB_EVENT_TIMEOUT;
    check(timeouts == 0, "no heartbeat timeout while the producer ran (%d)", timeouts);
    size_t mark = n_events;
    hx_sdo_client_result r;
    int rc = download_u16(&sdo, 0x1017, 0, 0, &r);
    uint64_t confirmed_ns = last_sdo_resp_ns;
    check(rc == HX_OK, "download 1017:00 = 0 (producer off) (%s)", sdo_describe(&sdo, &r, rc));
    const hx_hb_event *ev = wait_event(mark, HX_HB_EVENT_TIMEOUT, node, HX_NMT_STATE_UNKNOWN,
                                       HB_TIMEOUT_MS + 1000);
    uint64_t seen_ns = now();
    uint64_t deadline = last_hb_ns + HB_TIMEOUT_MS * MS;
    check(ev != NULL && ev->time_ns == deadline && seen_ns >= deadline &&
              seen_ns - deadline < 100 * MS,
          "heartbeat timeout of node %u reported %.1f ms after its last heartbeat (consumer time %u ms)",
          node, (double)(seen_ns - last_hb_ns) / 1e6, HB_TIMEOUT_MS);
    check(last_hb_ns < confirmed_ns, "no heartbeat after the peer confirmed 1017:00 = 0");
    hx_hb_node_state mon;
    hx_hb_consumer_node(&hb, node, &mon, NULL);
    check(mon == HX_HB_NODE_TIMEOUT && ev != NULL && ev->state == HX_NMT_STATE_OPERATIONAL,
          "node %u in TIMEOUT, last state %s", node,
          ev != NULL ? hx_nmt_state_str(ev->state) : "-");
}

static void check_unserved(void)
{
    static const uint8_t req[8] = { 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0 };
    /* abort 0x05040000 (timeout), 0x08000000 (general error), on 1000:00 */
    static const uint8_t abort_timeout[8] = { 0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05 };
    static const uint8_t abort_general[8] = { 0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x00, 0x08 };
    uint32_t id = hx_co_cob_id(HX_CO_FC_SDO_C2S, unserved);
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    hx_sdo_client_result r;
    char hex[32];

    raw_drain();
    uint64_t t0 = now();
    uint32_t v = 0;
    int rc = upload_u32(&sdo_none, 0x1000, 0, &v, &r);
    double took = ms_since(t0);
    check(rc == HX_ETIMEOUT && r.origin == HX_SDO_ORIGIN_CLIENT &&
              r.abort_code == HX_SDO_ABORT_TIMEOUT && took >= SDO_TIMEOUT_MS &&
              took < SDO_TIMEOUT_MS + 200.0,
          "%s, after %.0f ms", sdo_describe(&sdo_none, &r, rc), took);
    int got = raw_recv(&cf) == 0 && frame_is(&cf, id, req);
    got = got && raw_recv(&cf) == 0;
    hex8(cf.data, hex);
    check(got && frame_is(&cf, id, abort_timeout), "on the bus: request, then abort 0x%03X [%s]",
          (unsigned)id, got ? hex : "missing");

    /* A 5-byte answer while the upload waits: a protocol error, no data. */
    raw_drain();
    uint8_t buf[4] = { 0xAA, 0xAA, 0xAA, 0xAA };
    hx_can_frame tx;
    bool ready = false;
    hx_sdo_client_upload(&sdo_none, 0x1000, 0, buf, sizeof buf);
    t0 = now();
    rc = hx_sdo_client_process(&sdo_none, t0, &tx, &ready);
    if (ready)
        send_frame(&tx);
    got = raw_recv(&cf) == 0 && frame_is(&cf, id, req); /* the request is out */
    const uint8_t bad[5] = { 0x43, 0x00, 0x10, 0x00, 0x92 };
    raw_send(hx_co_cob_id(HX_CO_FC_SDO_S2C, unserved), 5, bad);
    rc = sdo_finish(&sdo_none, &r);
    took = ms_since(t0);
    static const uint8_t untouched[4] = { 0xAA, 0xAA, 0xAA, 0xAA };
    check(got && rc == HX_EPROTO && r.origin == HX_SDO_ORIGIN_CLIENT &&
              r.abort_code == HX_SDO_ABORT_GENERAL && r.size == 0 &&
              memcmp(buf, untouched, 4) == 0 && took < SDO_TIMEOUT_MS,
          "SDO response 0x%03X with DLC 5: %s, no data, after %.0f ms",
          hx_co_cob_id(HX_CO_FC_SDO_S2C, unserved), sdo_describe(&sdo_none, &r, rc), took);
    got = raw_recv(&cf) == 0;
    hex8(cf.data, hex);
    check(got && frame_is(&cf, id, abort_general), "on the bus: abort 0x%03X [%s]", (unsigned)id,
          got ? hex : "missing");
}

/* Heartbeats again after the timeout; then reset communication restores
 * the communication objects' defaults. */
static void check_reset_restores(void)
{
    hx_sdo_client_result r;
    size_t mark = n_events;
    int rc = download_u16(&sdo, 0x1017, 0, 250, &r);
    const hx_hb_event *rec = wait_event(mark, HX_HB_EVENT_RECOVERED, node, HX_NMT_STATE_OPERATIONAL,
                                        1000);
    check(rc == HX_OK && rec != NULL,
          "1017:00 = 250 ms: heartbeats again, consumer reports node %u recovered, operational",
          node);
    mark = n_events;
    send_nmt(HX_NMT_CMD_RESET_COMM, node);
    const hx_hb_event *ev = wait_event(mark, HX_HB_EVENT_BOOTUP, node, HX_NMT_STATE_BOOTUP, 2000);
    check(rc == HX_OK && ev != NULL, "NMT reset communication of node %u: boot-up reported as a reset",
          node);
    const expect *e = find_expect(0x1017, 0);
    uint16_t v = 0xFFFF;
    rc = upload_u16(&sdo, 0x1017, 0, &v, &r);
    check(rc == HX_OK && v == e->u32, "after the reset 1017:00 = %u, the EDS default %lu (%s)", v,
          (unsigned long)e->u32, sdo_describe(&sdo, &r, rc));
}

static void usage(FILE *to)
{
    fputs("usage: co_master_check IFACE NODE OTHER_NODE UNSERVED_NODE EXPECT...\n"
          "The hexavis CANopen master against tests/integration/canopen_peer.py serving\n"
          "NODE and OTHER_NODE on IFACE; UNSERVED_NODE is served by nobody.  EXPECT is\n"
          "an EDS value, \"u32:1000:00=0x00020192\" or \"str:1008:00=TEXT\"; needed are\n"
          "1000:00, 1018:01..04, 1008:00 and 1017:00 (tests/integration/canopen_check.sh\n"
          "passes them).  Last line \"canopen: N passed, M failed\"; status 1 on a\n"
          "failure, 2 on a usage error.\n",
          to);
}

int main(int argc, char **argv)
{
    /* Neither interface names, node numbers nor expectations start with '-'. */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        }
        if (argv[i][0] == '-') {
            fprintf(stderr, "co_master_check: unknown option '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    if (argc < 5) {
        usage(stderr);
        return 2;
    }
    ifname = argv[1];
    node = (uint8_t)atoi(argv[2]);
    other = (uint8_t)atoi(argv[3]);
    unserved = (uint8_t)atoi(argv[4]);
    for (int i = 5; i < argc; i++)
        if (parse_expect(argv[i]) != 0) {
            fprintf(stderr, "co_master_check: bad expectation '%s'\n", argv[i]);
            return 2;
        }
    find_expect(0x1000, 0); /* fail early when the caller forgot them */
    find_expect(0x1008, 0);
    find_expect(0x1017, 0);

    hx_can_socketcan_init(&sc, NULL);
    int err = hx_can_open(bus, ifname);
    raw = raw_open();
    hx_hb_config hcfg = hx_hb_default_config();
    hcfg.never_seen_timeout_ms = 0; /* start-up is waited for by check_bootup */
    const hx_hb_node_config ncfg[2] = { { node, HB_TIMEOUT_MS }, { other, HB_TIMEOUT_MS } };
    if (err != 0 || raw < 0 || hx_hb_consumer_init(&hb, &hcfg, ncfg, hb_nodes, 2) != HX_OK ||
        sdo_init(&sdo, node, SDO_PEER_TIMEOUT_MS) != HX_OK ||
        sdo_init(&sdo_other, other, SDO_PEER_TIMEOUT_MS) != HX_OK ||
        sdo_init(&sdo_none, unserved, SDO_TIMEOUT_MS) != HX_OK) {
        char msg[200];
        check(0, "set-up: %s", err != 0 ? hx_can_socketcan_strerror(err, ifname, msg, sizeof msg)
                                        : "raw socket, consumer or SDO clients");
    } else if (check_bootup()) {
        check_identity();
        check_device_name();
        check_pdo_layout();
        check_heartbeat_producer();
        check_test_buffer();
        check_nmt_start();
        check_bad_heartbeat();
        check_emcy();
        check_aborts();
        check_heartbeat_timeout();
        check_unserved();
        check_reset_restores();
    }
    hx_can_close(bus);
    if (raw >= 0)
        close(raw);
    printf("canopen: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
