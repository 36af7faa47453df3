/*
 * socketcan_check: the SocketCAN driver against a real (virtual) CAN bus.
 *
 *     tools/with-vcan -- build/release/tests/integration/socketcan_check vcan0 [DOWN_IF]
 *
 * DOWN_IF, if given, names a CAN interface that exists but is down (as root:
 * `ip link add dev hxdown0 type vcan`); opening it must give -ENETDOWN.
 * Two driver handles on the interface talk to each other; a plain CAN_RAW
 * socket injects error frames.  Checks payloads, filters, timestamps, the
 * SO_RXQ_OVFL drop count, error-frame decoding and the open errors, then
 * prints "socketcan: N passed, M failed" and exits 1 if anything failed.
 * The interface must carry no other traffic while it runs.
 */
#include "hexavis/drivers/can_socketcan.h"
#include "hexavis/drivers/clock_posix.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static int passed, failed;

#define CHECK(cond, ...)                                                       \
    do {                                                                       \
        if (cond) {                                                            \
            passed++;                                                          \
        } else {                                                               \
            failed++;                                                          \
            printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);             \
            printf(__VA_ARGS__);                                               \
            printf("\n");                                                      \
        }                                                                      \
    } while (0)

static const char *ifname;
static hx_can_socketcan sa, sb, sc_small;

static uint64_t mono_now(void)
{
    uint64_t t = 0;
    hx_clock_now_ns(hx_clock_posix(), &t);
    return t;
}

static uint64_t wall_now(void)
{
    uint64_t t = 0;
    hx_clock_wall_ns(hx_clock_posix(), &t);
    return t;
}

static hx_can_frame mk(uint32_t id, uint8_t flags, uint8_t dlc, uint8_t seed)
{
    hx_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = flags;
    f.dlc = dlc;
    for (uint8_t i = 0; i < dlc; i++)
        f.data[i] = (uint8_t)(seed * 31u + i * 7u + 1u);
    return f;
}

static int open_dev(hx_can_socketcan *s, int rcvbuf)
{
    hx_can_socketcan_config cfg;
    char msg[256];
    hx_can_socketcan_default_config(&cfg);
    cfg.rcvbuf_bytes = rcvbuf;
    hx_can_socketcan_init(s, &cfg);
    int err = hx_can_open(&s->dev, ifname);
    if (err != 0)
        printf("open: %s\n", hx_can_socketcan_strerror(err, ifname, msg, sizeof msg));
    return err;
}

/* Receive until a data frame or 1 s. */
static int recv1(hx_can *dev, hx_can_frame *f, hx_can_rx_meta *meta)
{
    return hx_can_recv(dev, f, meta, 1000000);
}

static void drain_rx(hx_can *dev)
{
    hx_can_frame f;
    while (hx_can_recv(dev, &f, NULL, 20000) == 0) {
    }
}

static void check_payloads(hx_can *a, hx_can *b)
{
    const hx_can_frame sent[] = {
        mk(0x201, 0, 8, 1),
        mk(0x000, 0, 2, 2),
        mk(0x7FF, 0, 0, 3),
        mk(0x1ABCDEF5, HX_CAN_FLAG_EFF, 5, 4),
        mk(0x181, HX_CAN_FLAG_RTR, 0, 5),
    };
    for (size_t i = 0; i < sizeof sent / sizeof sent[0]; i++) {
        hx_can_frame got;
        int err = hx_can_send(a, &sent[i], 100000);
        CHECK(err == 0, "send %zu: %d", i, err);
        err = recv1(b, &got, NULL);
        CHECK(err == 0, "recv %zu: %d", i, err);
        if (err != 0)
            continue;
        CHECK(got.id == sent[i].id && got.flags == sent[i].flags && got.dlc == sent[i].dlc &&
                  memcmp(got.data, sent[i].data, sent[i].dlc) == 0,
              "frame %zu: got id 0x%x flags %u dlc %u", i, (unsigned)got.id, got.flags, got.dlc);
    }
    hx_can_frame extra;
    CHECK(hx_can_recv(a, &extra, NULL, 20000) == -EAGAIN, "the sender heard its own frames");
}

static void check_filters(hx_can *a, hx_can *b)
{
    const hx_can_filter exact = { 0x181, HX_CAN_SFF_MASK, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR };
    int err = hx_can_set_filters(b, &exact, 1);
    CHECK(err == 0, "set_filters: %d", err);
    const hx_can_frame sent[] = {
        mk(0x182, 0, 1, 10),
        mk(0x181, HX_CAN_FLAG_EFF, 1, 11),
        mk(0x181, HX_CAN_FLAG_RTR, 0, 12),
        mk(0x181, 0, 3, 13),
    };
    for (size_t i = 0; i < 4; i++)
        CHECK(hx_can_send(a, &sent[i], 100000) == 0, "send %zu", i);
    hx_can_frame got;
    err = recv1(b, &got, NULL);
    CHECK(err == 0 && got.id == 0x181 && got.flags == 0 && got.dlc == 3 && got.data[0] == sent[3].data[0],
          "filtered recv: err %d id 0x%x flags %u", err, (unsigned)got.id, got.flags);
    CHECK(hx_can_recv(b, &got, NULL, 50000) == -EAGAIN, "a frame passed that should not");
}

/* b's filter passes 0x181 only (check_filters). */
static void check_timestamps(hx_can *a, hx_can *b)
{
    enum { N = 50 };
    uint64_t prev = 0;
    int monotonic = 1, kernel = 1, plausible = 1, wall_ok = 1;
    for (int i = 0; i < N; i++) {
        hx_can_frame f = mk(0x181, 0, 1, (uint8_t)i), got;
        hx_can_rx_meta meta;
        uint64_t before = mono_now();
        if (hx_can_send(a, &f, 100000) != 0 || recv1(b, &got, &meta) != 0) {
            CHECK(0, "exchange %d failed", i);
            return;
        }
        uint64_t after = mono_now();
        uint64_t wall = wall_now();
        if (got.timestamp_ns < prev)
            monotonic = 0;
        prev = got.timestamp_ns;
        if (!meta.hw_timestamp)
            kernel = 0;
        /* The kernel stamps between send and receive; 1 ms of slack for the
         * realtime-to-monotonic conversion, which is normally far better. */
        if (got.timestamp_ns + 1000000u < before || got.timestamp_ns > after)
            plausible = 0;
        if (meta.wall_ns > wall || wall - meta.wall_ns > 1000000000u)
            wall_ok = 0;
    }
    CHECK(kernel, "frames without a kernel timestamp");
    CHECK(monotonic, "timestamps went backwards");
    CHECK(plausible, "a timestamp outside [send - 1 ms, receive]");
    CHECK(wall_ok, "wall-clock stamps not within the last second");
}

/* A receiver with the smallest socket buffer, not reading while a burst
 * arrives: the kernel drops frames and SO_RXQ_OVFL counts them.  Every frame
 * sent is either received or counted, exactly. */
static void check_rx_overflow(hx_can *a)
{
    enum { BURST = 400 };
    if (open_dev(&sc_small, 1) != 0) {
        CHECK(0, "cannot open the small receiver");
        return;
    }
    hx_can *c = &sc_small.dev;
    const hx_can_filter only = { 0x281, HX_CAN_SFF_MASK, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR };
    hx_can_set_filters(c, &only, 1);
    int sent = 0;
    for (int i = 0; i < BURST; i++) {
        hx_can_frame f = mk(0x281, 0, 8, (uint8_t)i);
        if (hx_can_send(a, &f, 100000) == 0)
            sent++;
    }
    CHECK(hx_can_flush(a, 1000000) == 0, "burst not flushed");
    hx_can_frame got;
    int received = 0;
    while (hx_can_recv(c, &got, NULL, 0) == 0)
        received++;
    /* The count rides on the next frame queued after the drops. */
    hx_can_frame last = mk(0x281, 0, 1, 0);
    if (hx_can_send(a, &last, 100000) == 0)
        sent++;
    while (hx_can_recv(c, &got, NULL, 200000) == 0)
        received++;
    hx_can_stats st;
    hx_can_get_stats(c, &st);
    CHECK(sent == BURST + 1, "only %d of %d sent", sent, BURST + 1);
    CHECK(st.rx_overflows > 0, "no overflow counted (received %d of %d)", received, sent);
    CHECK(st.rx_overflows + (uint64_t)received == (uint64_t)sent,
          "received %d + dropped %llu != sent %d", received, (unsigned long long)st.rx_overflows, sent);
    CHECK(st.rx_errors == 0, "%llu rx errors (MSG_CTRUNC?)", (unsigned long long)st.rx_errors);
    printf("rx overflow: %d sent, %d received, %llu dropped\n", sent, received,
           (unsigned long long)st.rx_overflows);
    hx_can_close(c);
}

static int raw_socket(void)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0)
        return -1;
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)if_nametoindex(ifname);
    if (bind(s, (struct sockaddr *)&addr, sizeof addr) != 0) {
        close(s);
        return -1;
    }
    return s;
}

static int inject(int raw, canid_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = CAN_ERR_FLAG | cls;
    cf.len = CAN_ERR_DLC;
    cf.data[1] = d1;
    cf.data[6] = tec;
    cf.data[7] = rec;
    return write(raw, &cf, sizeof cf) == (ssize_t)sizeof cf ? 0 : -1;
}

/* Inject an error frame, then a data frame from a: when b returns the data
 * frame it has read the error frame before it. */
static hx_can_bus_state after_error(int raw, hx_can *a, hx_can *b, canid_t cls, uint8_t d1,
                                    hx_can_rx_meta *meta)
{
    hx_can_frame f = mk(0x181, 0, 1, 99), got;
    hx_can_bus_state s = HX_CAN_STATE_ERROR_ACTIVE;
    if (inject(raw, cls, d1, 140, 7) != 0) {
        CHECK(0, "error frame write failed");
        return s;
    }
    hx_can_send(a, &f, 100000);
    CHECK(recv1(b, &got, meta) == 0 && got.id == 0x181, "data frame after the error frame");
    hx_can_get_state(b, &s, NULL);
    return s;
}

static void check_error_frames(hx_can *a, hx_can *b)
{
    int raw = raw_socket();
    CHECK(raw >= 0, "raw socket for injection");
    if (raw < 0)
        return;
    hx_can_rx_meta meta;
    hx_can_stats before, after;
    hx_can_get_stats(b, &before);

    hx_can_bus_state s = after_error(raw, a, b, CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING, &meta);
    CHECK(s == HX_CAN_STATE_ERROR_WARNING, "warning: got %s", hx_can_bus_state_str(s));
    s = after_error(raw, a, b, CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_RX_PASSIVE, &meta);
    CHECK(s == HX_CAN_STATE_ERROR_PASSIVE, "passive: got %s", hx_can_bus_state_str(s));
    CHECK(meta.bus_state == HX_CAN_STATE_ERROR_PASSIVE, "meta bus state %s",
          hx_can_bus_state_str(meta.bus_state));
    hx_can_err_counters cnt;
    hx_can_get_state(b, &s, &cnt);
    CHECK(cnt.valid && cnt.tx_errors == 140 && cnt.rx_errors == 7, "counters %u/%u valid %d",
          cnt.tx_errors, cnt.rx_errors, cnt.valid);
    s = after_error(raw, a, b, CAN_ERR_BUSOFF, 0, &meta);
    CHECK(s == HX_CAN_STATE_BUS_OFF, "bus-off: got %s", hx_can_bus_state_str(s));
    s = after_error(raw, a, b, CAN_ERR_RESTARTED, 0, &meta);
    CHECK(s == HX_CAN_STATE_ERROR_ACTIVE, "restarted: got %s", hx_can_bus_state_str(s));

    hx_can_get_stats(b, &after);
    CHECK(after.bus_errors - before.bus_errors == 4, "bus_errors +%llu",
          (unsigned long long)(after.bus_errors - before.bus_errors));
    CHECK(after.bus_off_count - before.bus_off_count == 1, "bus_off_count");
    CHECK(after.rx_frames - before.rx_frames == 4, "error frames returned as data");
    /* a got the same error frames; reading them takes it through the same states. */
    drain_rx(a);
    hx_can_get_state(a, &s, NULL);
    hx_can_get_stats(a, &after);
    CHECK(s == HX_CAN_STATE_ERROR_ACTIVE && after.bus_off_count == 1 && after.bus_errors == 4,
          "a: %s, bus-off %llu, bus errors %llu", hx_can_bus_state_str(s),
          (unsigned long long)after.bus_off_count, (unsigned long long)after.bus_errors);
    close(raw);
}

static void check_open_errors(const char *down_ifname)
{
    hx_can_socketcan x;
    char msg[256];
    hx_can_socketcan_init(&x, NULL);
    int err = hx_can_open(&x.dev, "hxnope0");
    hx_can_socketcan_strerror(err, "hxnope0", msg, sizeof msg);
    CHECK(err == -ENODEV, "missing interface: %d (%s)", err, msg);
    CHECK(strstr(msg, "hxnope0") != NULL && strstr(msg, "no such CAN interface") != NULL,
          "message: %s", msg);
    printf("missing interface says: %s\n", msg);
    err = hx_can_open(&x.dev, "lo");
    CHECK(err == -ENODEV, "non-CAN interface lo: %d", err);
    if (down_ifname != NULL) {
        err = hx_can_open(&x.dev, down_ifname);
        hx_can_socketcan_strerror(err, down_ifname, msg, sizeof msg);
        CHECK(err == -ENETDOWN && strstr(msg, down_ifname) != NULL, "down interface: %d (%s)", err, msg);
        printf("down interface says: %s\n", msg);
    }
    hx_can_close(&x.dev);
}

static void usage(FILE *to)
{
    fputs("usage: socketcan_check [IFACE [DOWN_IF]]\n"
          "The SocketCAN driver against the otherwise idle CAN interface IFACE\n"
          "(default vcan0); DOWN_IF names an interface that exists but is down,\n"
          "whose opening must fail with ENETDOWN.  Last line \"socketcan: N passed,\n"
          "M failed\"; status 1 on a failure, 2 on a usage error.\n",
          to);
}

int main(int argc, char **argv)
{
    /* Anything starting with '-' is an option, so that a mistyped one is not
     * taken for an interface name. */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        }
        if (argv[i][0] == '-' || i > 2) {
            fprintf(stderr, "socketcan_check: %s '%s' (see --help)\n",
                    argv[i][0] == '-' ? "unknown option" : "unexpected argument", argv[i]);
            return 2;
        }
    }
    ifname = argc > 1 ? argv[1] : "vcan0";
    check_open_errors(argc > 2 ? argv[2] : NULL);
    if (open_dev(&sa, 0) != 0 || open_dev(&sb, 0) != 0) {
        failed++;
    } else {
        hx_can *a = &sa.dev, *b = &sb.dev;
        drain_rx(b);
        check_payloads(a, b);
        check_filters(a, b);
        check_timestamps(a, b);
        check_rx_overflow(a);
        check_error_frames(a, b);
        hx_can_stats st, stb;
        hx_can_get_stats(a, &st);
        hx_can_get_stats(b, &stb);
        CHECK(st.tx_errors == 0 && st.tx_rejected == 0 && st.tx_dropped == 0,
              "a: tx_errors %llu rejected %llu dropped %llu", (unsigned long long)st.tx_errors,
              (unsigned long long)st.tx_rejected, (unsigned long long)st.tx_dropped);
        printf("a: tx %llu (queued %llu), b: rx %llu\n", (unsigned long long)st.tx_frames,
               (unsigned long long)st.tx_queued, (unsigned long long)stb.rx_frames);
        hx_can_close(a);
        hx_can_close(b);
    }
    printf("socketcan: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
