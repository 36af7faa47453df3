/*
 * The SocketCAN driver against a fake system-call table: open and its error
 * mapping, the TX queue under EAGAIN / ENOBUFS (priority, stale PDO
 * replacement, full queue, no busy spin), receive with control messages
 * (timestamps, SO_RXQ_OVFL, MSG_CTRUNC), error-frame decoding, bus-off, and
 * a socket that fails (POLLERR, POLLHUP, POLLNVAL).  Time is the fake's:
 * poll() advances it by its timeout, so nothing here sleeps.
 */
#include "hx_test.h"

#include "../support/can_test.h"
#include "hexavis/drivers/can_socketcan.h"

#include "../../drivers/can_socketcan_sys.h"

#include <errno.h>
#include <limits.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>

#define FAKE_FD 42
#define FAKE_IFINDEX 7
#define REAL_MINUS_MONO 1700000000000000000ull /* wall clock = monotonic + this */

typedef struct rx_item {
    struct can_frame cf;
    bool has_ts;
    uint64_t ts_real_ns;
    bool has_drops;
    uint32_t drops;
    bool ctrunc; /* the kernel says it cut the control data */
} rx_item;

static struct fake {
    uint64_t mono_ns;
    int socket_errno, index_errno, flags_errno, bind_errno, ts_errno;
    short if_flags;
    int close_calls;
    struct { int level, name; unsigned char val[64]; socklen_t len; } opts[16];
    int n_opts;
    struct sockaddr_can bound;
    /* write: errno for each call in turn (0: success); after the script, write_default */
    int write_script[32];
    int n_script, script_pos, write_default;
    int write_calls;
    struct can_frame written[64];
    int n_written;
    bool pollout_ready;
    int poll_calls;
    int pollout_polls; /* polls that asked for POLLOUT */
    rx_item rx[16];
    int n_rx, rx_pos;
    /* the socket's pending error (SO_ERROR), as CAN_RAW sets it when the
     * interface goes down: POLLERR while set, taken by getsockopt() or recvmsg() */
    int so_error;
    short poll_extra; /* revents poll() adds whatever was asked (POLLHUP, ...) */
} F;

static int f_socket(int d, int t, int p)
{
    if (F.socket_errno) {
        errno = F.socket_errno;
        return -1;
    }
    assert_int_equal(d, PF_CAN);
    assert_int_equal(t, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC);
    assert_int_equal(p, CAN_RAW);
    return FAKE_FD;
}

static int f_ioctl(int fd, unsigned long req, void *arg)
{
    struct ifreq *ifr = arg;
    assert_int_equal(fd, FAKE_FD);
    if (req == SIOCGIFINDEX) {
        if (F.index_errno) {
            errno = F.index_errno;
            return -1;
        }
        ifr->ifr_ifindex = FAKE_IFINDEX;
        return 0;
    }
    if (req == SIOCGIFFLAGS) {
        if (F.flags_errno) {
            errno = F.flags_errno;
            return -1;
        }
        ifr->ifr_flags = F.if_flags;
        return 0;
    }
    fail_msg("unexpected ioctl 0x%lx", req);
    return -1;
}

static int f_setsockopt(int fd, int level, int name, const void *val, socklen_t len)
{
    assert_int_equal(fd, FAKE_FD);
    if (level == SOL_SOCKET && name == SO_TIMESTAMPING && F.ts_errno) {
        errno = F.ts_errno;
        return -1;
    }
    assert_true(F.n_opts < 16 && len <= 64);
    F.opts[F.n_opts].level = level;
    F.opts[F.n_opts].name = name;
    F.opts[F.n_opts].len = len;
    if (len > 0)
        memcpy(F.opts[F.n_opts].val, val, len);
    F.n_opts++;
    return 0;
}

static int f_getsockopt(int fd, int level, int name, void *val, socklen_t *len)
{
    assert_int_equal(fd, FAKE_FD);
    assert_int_equal(level, SOL_SOCKET);
    assert_int_equal(name, SO_ERROR);
    assert_int_equal(*len, sizeof(int));
    memcpy(val, &F.so_error, sizeof F.so_error);
    F.so_error = 0;
    return 0;
}

static int f_bind(int fd, const struct sockaddr *a, socklen_t len)
{
    assert_int_equal(fd, FAKE_FD);
    if (F.bind_errno) {
        errno = F.bind_errno;
        return -1;
    }
    assert_int_equal(len, sizeof F.bound);
    memcpy(&F.bound, a, sizeof F.bound);
    return 0;
}

static ssize_t f_write(int fd, const void *buf, size_t len)
{
    assert_int_equal(fd, FAKE_FD);
    assert_int_equal(len, sizeof(struct can_frame));
    F.write_calls++;
    int e = F.script_pos < F.n_script ? F.write_script[F.script_pos++] : F.write_default;
    if (e == 0 && !F.pollout_ready)
        e = EAGAIN; /* the socket's send buffer is still full */
    if (e) {
        errno = e;
        return -1;
    }
    assert_true(F.n_written < 64);
    memcpy(&F.written[F.n_written++], buf, len);
    return (ssize_t)len;
}

/* Lay out control messages the way the kernel's put_cmsg() does: a cmsg
 * that does not fit is cut and MSG_CTRUNC set. */
static void put_cmsg(struct msghdr *m, size_t *used, int type, const void *data, size_t len)
{
    size_t room = m->msg_controllen - *used;
    if (room < CMSG_LEN(len)) {
        m->msg_flags |= MSG_CTRUNC;
        *used = m->msg_controllen;
        return;
    }
    struct cmsghdr *c = (struct cmsghdr *)(void *)((char *)m->msg_control + *used);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = type;
    c->cmsg_len = CMSG_LEN(len);
    memcpy(CMSG_DATA(c), data, len);
    *used += CMSG_SPACE(len) < room ? CMSG_SPACE(len) : room;
}

static ssize_t f_recvmsg(int fd, struct msghdr *m, int flags)
{
    assert_int_equal(fd, FAKE_FD);
    assert_true(flags & MSG_DONTWAIT);
    if (F.so_error) { /* the kernel reports a pending error before any frame */
        errno = F.so_error;
        F.so_error = 0;
        return -1;
    }
    if (F.rx_pos == F.n_rx) {
        errno = EAGAIN;
        return -1;
    }
    const rx_item *it = &F.rx[F.rx_pos++];
    assert_true(m->msg_iovlen == 1 && m->msg_iov[0].iov_len >= sizeof it->cf);
    memcpy(m->msg_iov[0].iov_base, &it->cf, sizeof it->cf);
    m->msg_flags = 0;
    size_t used = 0;
    if (it->has_ts) {
        struct scm_timestamping ts;
        memset(&ts, 0, sizeof ts);
        ts.ts[0].tv_sec = (time_t)(it->ts_real_ns / 1000000000u);
        ts.ts[0].tv_nsec = (long)(it->ts_real_ns % 1000000000u);
        put_cmsg(m, &used, SO_TIMESTAMPING, &ts, sizeof ts);
    }
    if (it->has_drops)
        put_cmsg(m, &used, SO_RXQ_OVFL, &it->drops, sizeof it->drops);
    if (it->ctrunc)
        m->msg_flags |= MSG_CTRUNC;
    m->msg_controllen = used;
    return (ssize_t)sizeof it->cf;
}

static int f_poll(struct pollfd *p, nfds_t n, int64_t timeout_ns)
{
    assert_int_equal(n, 1);
    assert_int_equal(p->fd, FAKE_FD);
    F.poll_calls++;
    assert_true(F.poll_calls < 1000); /* a spinning driver ends here */
    p->revents = 0;
    if (p->events & POLLOUT)
        F.pollout_polls++;
    if ((p->events & POLLOUT) && F.pollout_ready)
        p->revents |= POLLOUT;
    if ((p->events & POLLIN) && F.rx_pos < F.n_rx)
        p->revents |= POLLIN;
    if (F.so_error)
        p->revents |= POLLERR;
    p->revents |= F.poll_extra;
    if (p->revents)
        return 1;
    if (timeout_ns < 0)
        fail_msg("poll would block forever (events 0x%x)", p->events);
    F.mono_ns += (uint64_t)timeout_ns;
    return 0;
}

static int f_close(int fd)
{
    assert_int_equal(fd, FAKE_FD);
    F.close_calls++;
    return 0;
}

static uint64_t f_mono(void) { return F.mono_ns; }
static uint64_t f_real(void) { return F.mono_ns + REAL_MINUS_MONO; }

static const struct hx_can_socketcan_sys fake_sys = {
    .socket = f_socket,
    .ioctl = f_ioctl,
    .setsockopt = f_setsockopt,
    .getsockopt = f_getsockopt,
    .bind = f_bind,
    .write = f_write,
    .recvmsg = f_recvmsg,
    .poll = f_poll,
    .close = f_close,
    .mono_ns = f_mono,
    .real_ns = f_real,
};

static void fake_reset(void)
{
    memset(&F, 0, sizeof F);
    F.mono_ns = 1000000000000ull; /* 1000 s after boot */
    F.if_flags = IFF_UP | IFF_RUNNING | IFF_NOARP;
    F.pollout_ready = true;
}

static hx_can_socketcan SC;

static hx_can *open_dev(size_t txq_capacity, int rcvbuf)
{
    hx_can_socketcan_config cfg;
    hx_can_socketcan_default_config(&cfg);
    cfg.sys = &fake_sys;
    cfg.txq_capacity = txq_capacity;
    cfg.rcvbuf_bytes = rcvbuf;
    assert_int_equal(hx_can_socketcan_init(&SC, &cfg), 0);
    assert_int_equal(hx_can_open(&SC.dev, "vcan0"), 0);
    return &SC.dev;
}

static int setup(void **state)
{
    (void)state;
    fake_reset();
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    hx_can_close(&SC.dev);
    return 0;
}

static const void *find_opt(int level, int name, socklen_t *len)
{
    for (int i = 0; i < F.n_opts; i++)
        if (F.opts[i].level == level && F.opts[i].name == name) {
            *len = F.opts[i].len;
            return F.opts[i].val;
        }
    return NULL;
}

static hx_can_stats stats_of(hx_can *dev)
{
    hx_can_stats st;
    assert_int_equal(hx_can_get_stats(dev, &st), 0);
    return st;
}

/* ---- open ------------------------------------------------------------- */

static void test_open_sets_up_socket(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 4096);
    socklen_t len;
    const void *v;

    assert_int_equal(hx_can_socketcan_fd(&SC), FAKE_FD);
    assert_int_equal(F.bound.can_family, AF_CAN);
    assert_int_equal(F.bound.can_ifindex, FAKE_IFINDEX);
    assert_non_null(v = find_opt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &len));
    assert_int_equal(len, sizeof(can_err_mask_t));
    assert_int_equal(*(const can_err_mask_t *)v, 0x1FFFFFFFu); /* every error class */
    assert_non_null(v = find_opt(SOL_SOCKET, SO_RXQ_OVFL, &len));
    assert_int_equal(*(const int *)v, 1);
    assert_non_null(v = find_opt(SOL_SOCKET, SO_TIMESTAMPING, &len));
    assert_int_equal(*(const int *)v, (1 << 3) | (1 << 4)); /* RX_SOFTWARE | SOFTWARE */
    assert_non_null(v = find_opt(SOL_SOCKET, SO_RCVBUF, &len));
    assert_int_equal(*(const int *)v, 4096);
    assert_int_equal(hx_can_open(dev, "vcan0"), -EALREADY);

    hx_can_bus_state s;
    hx_can_err_counters c;
    assert_int_equal(hx_can_get_state(dev, &s, &c), 0);
    assert_int_equal(s, HX_CAN_STATE_ERROR_ACTIVE);
    assert_false(c.valid);
    assert_int_equal(hx_can_close(dev), 0);
    assert_int_equal(F.close_calls, 1);
    assert_int_equal(hx_can_socketcan_fd(&SC), -1);
}

static void expect_open_error(int want, const char *msg_part)
{
    hx_can_socketcan_config cfg;
    hx_can_socketcan_default_config(&cfg);
    cfg.sys = &fake_sys;
    assert_int_equal(hx_can_socketcan_init(&SC, &cfg), 0);
    int err = hx_can_open(&SC.dev, "can7");
    assert_int_equal(err, want);
    assert_int_equal(hx_can_socketcan_fd(&SC), -1);
    char buf[256];
    const char *m = hx_can_socketcan_strerror(err, "can7", buf, sizeof buf);
    if (strstr(m, "can7") == NULL || strstr(m, msg_part) == NULL)
        fail_msg("message \"%s\" lacks \"can7\" or \"%s\"", m, msg_part);
}

static void test_open_errors(void **state)
{
    (void)state;
    F.index_errno = ENODEV;
    expect_open_error(-ENODEV, "no such CAN interface");
    assert_int_equal(F.close_calls, 1); /* the socket is not leaked */
    fake_reset();
    F.bind_errno = ENODEV; /* what CAN_RAW says for a non-CAN interface */
    expect_open_error(-ENODEV, "no such CAN interface");
    fake_reset();
    F.bind_errno = ENODEV; /* a non-CAN interface that is also down: not CAN first */
    F.if_flags = 0;
    expect_open_error(-ENODEV, "no such CAN interface");
    fake_reset();
    F.if_flags = 0;
    expect_open_error(-ENETDOWN, "down");
    fake_reset();
    F.socket_errno = EAFNOSUPPORT;
    expect_open_error(-EAFNOSUPPORT, "no SocketCAN");
    assert_int_equal(F.close_calls, 0);
    fake_reset();
    F.socket_errno = EPROTONOSUPPORT; /* can.ko without can-raw.ko */
    expect_open_error(-EAFNOSUPPORT, "no SocketCAN");
    fake_reset();
    F.socket_errno = EPERM;
    expect_open_error(-EPERM, "permission denied");
    fake_reset();
    F.socket_errno = EACCES;
    expect_open_error(-EACCES, "permission denied");

    fake_reset();
    hx_can_socketcan_init(&SC, NULL);
    assert_int_equal(hx_can_open(&SC.dev, "sixteen-chars-xx"), -EINVAL);
    assert_int_equal(hx_can_open(&SC.dev, ""), -EINVAL);
    hx_can_socketcan_config cfg;
    hx_can_socketcan_default_config(&cfg);
    cfg.txq_capacity = 0;
    assert_int_equal(hx_can_socketcan_init(&SC, &cfg), -EINVAL);
    cfg.txq_capacity = HX_CAN_SOCKETCAN_TXQ_MAX + 1u;
    assert_int_equal(hx_can_socketcan_init(&SC, &cfg), -EINVAL);
    hx_can_socketcan_init(&SC, NULL);
    hx_can_frame f = hx_test_frame_fill(0x201, 0, 1, 0);
    assert_int_equal(hx_can_send(&SC.dev, &f, 0), -EBADF);
    assert_int_equal(hx_can_recv(&SC.dev, &f, NULL, 0), -EBADF);

    /* a value that is no errno at all is worded, not negated (UBSan
     * catches -INT_MIN) */
    char buf[64];
    assert_string_equal(hx_can_socketcan_strerror(INT_MIN, "can7", buf, sizeof buf),
                        "can7: unknown error -2147483648");
}

static void test_no_kernel_timestamps_is_not_fatal(void **state)
{
    (void)state;
    F.ts_errno = EINVAL;
    hx_can *dev = open_dev(8, 0);
    socklen_t len;
    assert_null(find_opt(SOL_SOCKET, SO_RCVBUF, &len)); /* 0: kernel default kept */
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x181, .len = 1 } };
    hx_can_frame f;
    hx_can_rx_meta meta;
    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0);
    assert_false(meta.hw_timestamp);
    assert_int_equal(f.timestamp_ns, F.mono_ns);
}

static void test_filters_translated(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    const hx_can_filter fl[2] = {
        { 0x181, HX_CAN_SFF_MASK, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR },
        { 0x12345678, HX_CAN_EFF_MASK, HX_CAN_FLAG_EFF, HX_CAN_FLAG_EFF },
    };
    F.n_opts = 0;
    assert_int_equal(hx_can_set_filters(dev, fl, 2), 0);
    socklen_t len;
    const struct can_filter *k = find_opt(SOL_CAN_RAW, CAN_RAW_FILTER, &len);
    assert_non_null(k);
    assert_int_equal(len, 2 * sizeof(struct can_filter));
    /* CAN_EFF_FLAG 0x80000000, CAN_RTR_FLAG 0x40000000. */
    assert_int_equal(k[0].can_id, 0x181u);
    assert_int_equal(k[0].can_mask, 0xC00007FFu);
    assert_int_equal(k[1].can_id, 0x92345678u);
    assert_int_equal(k[1].can_mask, 0x9FFFFFFFu);
    F.n_opts = 0;
    assert_int_equal(hx_can_set_filters(dev, NULL, 0), 0);
    assert_non_null(find_opt(SOL_CAN_RAW, CAN_RAW_FILTER, &len));
    assert_int_equal(len, 0);
}

/* ---- transmit ---------------------------------------------------------- */

static void test_direct_write(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame f = hx_test_frame_fill(0x1ABCDEF0 & HX_CAN_EFF_MASK, 0, 3, 0x5A);
    f.flags = HX_CAN_FLAG_EFF;
    assert_int_equal(hx_can_send(dev, &f, 0), 0);
    assert_int_equal(F.n_written, 1);
    assert_int_equal(F.written[0].can_id, 0x1ABCDEF0u | 0x80000000u);
    assert_int_equal(F.written[0].len, 3);
    assert_int_equal(F.written[0].data[2], 0x5A);
    assert_int_equal(F.poll_calls, 0);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_frames, 1);
    assert_int_equal(st.tx_queued, 0);
    f.dlc = 9;
    assert_int_equal(hx_can_send(dev, &f, 0), -EINVAL);
}

/* ENOBUFS: frames wait in the queue and leave SYNC, PDO, SDO. */
static void test_enobufs_queues_by_priority(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.write_script[F.n_script++] = ENOBUFS;
    hx_can_frame sdo = hx_test_frame_fill(0x601, 0, 8, 1);
    hx_can_frame pdo = hx_test_frame_fill(0x201, 0, 4, 2);
    hx_can_frame sync = hx_test_frame_fill(0x080, 0, 0, 0);
    assert_int_equal(hx_can_send(dev, &sdo, 0), 0);
    assert_int_equal(hx_can_send(dev, &pdo, 0), 0);
    assert_int_equal(hx_can_send(dev, &sync, 0), 0);
    /* Within the back-off nothing is tried again. */
    assert_int_equal(F.write_calls, 1);
    assert_int_equal(stats_of(dev).tx_pending, 3);

    assert_int_equal(hx_can_flush(dev, 10000), 0);
    assert_int_equal(F.n_written, 3);
    assert_int_equal(F.written[0].can_id, 0x080);
    assert_int_equal(F.written[1].can_id, 0x201);
    assert_int_equal(F.written[2].can_id, 0x601);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_frames, 3);
    assert_int_equal(st.tx_queued, 3);
    assert_int_equal(st.tx_pending, 0);
    assert_int_equal(st.tx_rejected, 0);
}

static void test_stale_pdo_replaced(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.write_script[F.n_script++] = ENOBUFS;
    for (uint8_t v = 1; v <= 3; v++) {
        hx_can_frame pdo = hx_test_frame_fill(0x201, 0, 2, v);
        assert_int_equal(hx_can_send(dev, &pdo, 0), 0);
    }
    assert_int_equal(hx_can_flush(dev, HX_CAN_FOREVER), 0);
    assert_int_equal(F.n_written, 1);
    assert_int_equal(F.written[0].data[0], 3);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_replaced, 2);
    assert_int_equal(st.tx_queued, 1);
    assert_int_equal(st.tx_frames, 1);
}

/* A full queue waits for the timeout, then refuses: with ENOBUFS forever
 * and a 10 ms timeout the back-off (0.25, 0.5, 1, 2, 4, 4 ms) allows only a
 * handful of write attempts and polls, not a spin. */
static void test_full_queue_times_out_without_spinning(void **state)
{
    (void)state;
    hx_can *dev = open_dev(2, 0);
    F.write_default = ENOBUFS;
    hx_can_frame s1 = hx_test_frame_fill(0x601, 0, 8, 1);
    hx_can_frame s2 = hx_test_frame_fill(0x602, 0, 8, 2);
    hx_can_frame s3 = hx_test_frame_fill(0x603, 0, 8, 3);
    assert_int_equal(hx_can_send(dev, &s1, 0), 0);
    assert_int_equal(hx_can_send(dev, &s2, 0), 0);
    assert_int_equal(hx_can_send(dev, &s3, 0), -ENOBUFS); /* timeout 0: at once */
    assert_int_equal(F.poll_calls, 0);

    uint64_t t0 = F.mono_ns;
    assert_int_equal(hx_can_send(dev, &s3, 10000), -ENOBUFS);
    assert_true(F.mono_ns - t0 >= 10000000u);
    /* write attempts: 1 first + one per back-off expiry within 10 ms: at
     * 0.25, 0.75, 1.75, 3.75, 7.75 ms after the first => 6 */
    assert_int_equal(F.write_calls, 6);
    assert_true(F.poll_calls <= 6);
    assert_int_equal(F.pollout_polls, 0); /* ENOBUFS: POLLOUT would be always set */

    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_rejected, 2);
    assert_int_equal(st.tx_pending, 2);
    assert_int_equal(st.tx_frames, 0);

    /* The queue still takes a fresh PDO value when it can replace. */
    F.write_default = 0;
    assert_int_equal(hx_can_flush(dev, HX_CAN_FOREVER), 0);
    assert_int_equal(F.n_written, 2);
    assert_int_equal(F.written[0].can_id, 0x601);
}

static void test_full_queue_still_replaces_pdo(void **state)
{
    (void)state;
    hx_can *dev = open_dev(2, 0);
    F.write_default = ENOBUFS;
    hx_can_frame p1 = hx_test_frame_fill(0x201, 0, 1, 1);
    hx_can_frame sdo = hx_test_frame_fill(0x601, 0, 8, 0);
    hx_can_frame p2 = hx_test_frame_fill(0x201, 0, 1, 2);
    assert_int_equal(hx_can_send(dev, &p1, 0), 0);
    assert_int_equal(hx_can_send(dev, &sdo, 0), 0);
    assert_int_equal(hx_can_send(dev, &p2, 0), 0);
    assert_int_equal(stats_of(dev).tx_replaced, 1);
    assert_int_equal(stats_of(dev).tx_rejected, 0);
}

/* EAGAIN (socket buffer full): the frame waits for POLLOUT, which recv
 * also listens for, and leaves when it comes. */
static void test_eagain_retried_on_pollout(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.write_script[F.n_script++] = EAGAIN;
    F.pollout_ready = false;
    hx_can_frame pdo = hx_test_frame_fill(0x201, 0, 1, 7), f;
    assert_int_equal(hx_can_send(dev, &pdo, 0), 0);
    assert_int_equal(F.n_written, 0);
    assert_int_equal(hx_can_recv(dev, &f, NULL, 2000), -EAGAIN);
    assert_int_equal(F.n_written, 0); /* POLLOUT never came */
    assert_int_equal(F.pollout_polls, 1);
    F.pollout_ready = true;
    assert_int_equal(hx_can_recv(dev, &f, NULL, 2000), -EAGAIN);
    assert_int_equal(F.n_written, 1);
    assert_int_equal(F.written[0].data[0], 7);
    assert_int_equal(stats_of(dev).tx_pending, 0);
    assert_int_equal(hx_can_flush(dev, 0), 0);
}

static void test_hard_write_errors(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame a = hx_test_frame_fill(0x201, 0, 1, 1), b = hx_test_frame_fill(0x202, 0, 1, 2), f;

    F.write_script[F.n_script++] = ENETDOWN;
    assert_int_equal(hx_can_send(dev, &a, 0), -ENETDOWN);
    assert_int_equal(stats_of(dev).tx_errors, 1);
    assert_int_equal(stats_of(dev).tx_pending, 0);

    /* A queued frame that then fails: discarded, counted, and reported by
     * the next send, which sends nothing itself. */
    F.write_script[F.n_script++] = ENOBUFS;
    F.write_script[F.n_script++] = ENETDOWN;
    assert_int_equal(hx_can_send(dev, &a, 0), 0);
    F.mono_ns += 1000000u; /* past the back-off */
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), -EAGAIN);
    int before = F.write_calls;
    assert_int_equal(hx_can_send(dev, &b, 0), -ENETDOWN);
    assert_int_equal(F.write_calls, before);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_dropped, 1);
    assert_int_equal(st.tx_errors, 2);
    assert_int_equal(hx_can_send(dev, &b, 0), 0);
    assert_int_equal(F.n_written, 1);
    assert_int_equal(F.written[0].can_id, 0x202);
}

static void test_close_counts_queued_as_dropped(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.write_default = ENOBUFS;
    hx_can_frame a = hx_test_frame_fill(0x201, 0, 1, 1), b = hx_test_frame_fill(0x601, 0, 1, 2);
    assert_int_equal(hx_can_send(dev, &a, 0), 0);
    assert_int_equal(hx_can_send(dev, &b, 0), 0);
    assert_int_equal(hx_can_flush(dev, 1000), -ETIMEDOUT);
    assert_int_equal(hx_can_close(dev), 0);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_dropped, 2);
    assert_int_equal(st.tx_pending, 0);
}

/* ---- receive ----------------------------------------------------------- */

static void test_rx_timestamp_to_monotonic(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    uint64_t real_now = F.mono_ns + REAL_MINUS_MONO;
    /* Stamped by the kernel 5 ms before the read. */
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x181, .len = 2, .data = { 0xAA, 0xBB } },
                                .has_ts = true, .ts_real_ns = real_now - 5000000u };
    /* Stamped 1 ms before the first one (a wall-clock step): held at the first. */
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x182, .len = 0 }, .has_ts = true,
                                .ts_real_ns = real_now - 6000000u };
    /* Stamped "in the future" (the wall clock was stepped back): age 0. */
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x183 | CAN_RTR_FLAG, .len = 0 },
                                .has_ts = true, .ts_real_ns = real_now + 9000000u };

    hx_can_frame f;
    hx_can_rx_meta meta;
    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0);
    assert_int_equal(f.id, 0x181);
    assert_int_equal(f.dlc, 2);
    assert_int_equal(f.data[1], 0xBB);
    assert_int_equal(f.timestamp_ns, F.mono_ns - 5000000u);
    assert_int_equal(meta.wall_ns, real_now - 5000000u);
    assert_true(meta.hw_timestamp);

    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0);
    assert_int_equal(f.id, 0x182);
    assert_int_equal(f.timestamp_ns, F.mono_ns - 5000000u);
    assert_int_equal(meta.wall_ns, real_now - 6000000u);

    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0);
    assert_int_equal(f.id, 0x183);
    assert_int_equal(f.flags, HX_CAN_FLAG_RTR);
    assert_int_equal(f.timestamp_ns, F.mono_ns);
    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), -EAGAIN);
    assert_int_equal(stats_of(dev).rx_frames, 3);
}

/* SO_RXQ_OVFL carries the cumulative drop count; the driver's buffer must
 * hold it next to the three timespecs, or MSG_CTRUNC hides it. */
static void test_rx_overflow_count(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    uint64_t real_now = F.mono_ns + REAL_MINUS_MONO;
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281, .len = 1 }, .has_ts = true,
                                .ts_real_ns = real_now };
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281, .len = 1 }, .has_ts = true,
                                .ts_real_ns = real_now, .has_drops = true, .drops = 3 };
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281, .len = 1 }, .has_ts = true,
                                .ts_real_ns = real_now, .has_drops = true, .drops = 3 };
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281, .len = 1 }, .has_ts = true,
                                .ts_real_ns = real_now, .has_drops = true, .drops = 10 };
    hx_can_frame f;
    static const uint64_t want[] = { 0, 3, 3, 10 };
    for (int i = 0; i < 4; i++) {
        assert_int_equal(hx_can_recv(dev, &f, NULL, 0), 0);
        assert_int_equal(stats_of(dev).rx_overflows, want[i]);
    }
    assert_int_equal(stats_of(dev).rx_errors, 0); /* no MSG_CTRUNC */
}

static void test_rx_overflow_count_wraps(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281 }, .has_drops = true, .drops = 0xFFFFFFFEu };
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281 }, .has_drops = true, .drops = 2u };
    hx_can_frame f;
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), 0);
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), 0);
    assert_int_equal(stats_of(dev).rx_overflows, 0xFFFFFFFEull + 4u);
}

static void test_rx_ctrunc_counted(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x281, .len = 1, .data = { 9 } }, .ctrunc = true };
    hx_can_frame f;
    hx_can_rx_meta meta;
    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0); /* the frame itself is good */
    assert_int_equal(f.data[0], 9);
    assert_false(meta.hw_timestamp);
    assert_int_equal(stats_of(dev).rx_errors, 1);
}

static rx_item err_frame(canid_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
    rx_item it;
    memset(&it, 0, sizeof it);
    it.cf.can_id = CAN_ERR_FLAG | cls;
    it.cf.len = CAN_ERR_DLC;
    it.cf.data[1] = d1;
    it.cf.data[6] = tec;
    it.cf.data[7] = rec;
    return it;
}

static void expect_state(hx_can *dev, hx_can_bus_state want)
{
    hx_can_bus_state s;
    assert_int_equal(hx_can_get_state(dev, &s, NULL), 0);
    if (s != want)
        fail_msg("state %s, expected %s", hx_can_bus_state_str(s), hx_can_bus_state_str(want));
}

static void test_error_frames_decoded(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame f;
    hx_can_rx_meta meta;

    F.rx[F.n_rx++] = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING, 0, 0);
    F.rx[F.n_rx++] = (rx_item){ .cf = { .can_id = 0x181, .len = 1, .data = { 1 } } };
    /* The error frame is consumed, the data frame returned. */
    assert_int_equal(hx_can_recv(dev, &f, &meta, 0), 0);
    assert_int_equal(f.id, 0x181);
    assert_int_equal(meta.bus_state, HX_CAN_STATE_ERROR_WARNING);
    expect_state(dev, HX_CAN_STATE_ERROR_WARNING);

    F.rx[F.n_rx++] = err_frame(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_RX_PASSIVE, 12, 135);
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), -EAGAIN); /* no data frame */
    expect_state(dev, HX_CAN_STATE_ERROR_PASSIVE);
    hx_can_bus_state s;
    hx_can_err_counters c;
    hx_can_get_state(dev, &s, &c);
    assert_true(c.valid);
    assert_int_equal(c.tx_errors, 12);
    assert_int_equal(c.rx_errors, 135);

    F.rx[F.n_rx++] = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE, 0, 0);
    hx_can_recv(dev, &f, NULL, 0);
    expect_state(dev, HX_CAN_STATE_ERROR_ACTIVE);

    F.rx[F.n_rx++] = err_frame(CAN_ERR_BUSOFF, 0, 0, 0);
    hx_can_recv(dev, &f, NULL, 0);
    expect_state(dev, HX_CAN_STATE_BUS_OFF);
    F.rx[F.n_rx++] = err_frame(CAN_ERR_BUSOFF, 0, 0, 0); /* no second transition */
    hx_can_recv(dev, &f, NULL, 0);
    F.rx[F.n_rx++] = err_frame(CAN_ERR_RESTARTED, 0, 0, 0);
    hx_can_recv(dev, &f, NULL, 0);
    expect_state(dev, HX_CAN_STATE_ERROR_ACTIVE);

    /* Controller overflow and a protocol error: counted, state unchanged. */
    F.rx[F.n_rx++] = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW, 0, 0);
    F.rx[F.n_rx++] = err_frame(CAN_ERR_PROT | CAN_ERR_ACK, 0, 0, 0);
    hx_can_recv(dev, &f, NULL, 0);
    expect_state(dev, HX_CAN_STATE_ERROR_ACTIVE);

    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.bus_errors, 8);
    assert_int_equal(st.bus_off_count, 1);
    assert_int_equal(st.ctrl_overflows, 1);
    assert_int_equal(st.rx_frames, 1);
}

/* Bus-off as read from an error frame: send refuses, and flush with frames
 * queued, until the restart is read; the queued frame then leaves. */
static void test_bus_off_refuses_until_restart(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame a = hx_test_frame_fill(0x201, 0, 1, 1), b = hx_test_frame_fill(0x202, 0, 1, 2), f;

    F.write_script[F.n_script++] = ENOBUFS;
    assert_int_equal(hx_can_send(dev, &a, 0), 0); /* queued, back-off running */
    F.rx[F.n_rx++] = err_frame(CAN_ERR_BUSOFF, 0, 0, 0);
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), -EAGAIN);
    expect_state(dev, HX_CAN_STATE_BUS_OFF);
    int writes = F.write_calls;
    assert_int_equal(hx_can_send(dev, &b, HX_CAN_FOREVER), -ENETDOWN);
    assert_int_equal(hx_can_flush(dev, HX_CAN_FOREVER), -ENETDOWN);
    assert_int_equal(F.write_calls, writes);
    assert_int_equal(F.poll_calls, 0);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_pending, 1); /* a stays queued, b was never taken */
    assert_int_equal(st.tx_queued, 1);

    F.rx[F.n_rx++] = err_frame(CAN_ERR_RESTARTED, 0, 0, 0);
    assert_int_equal(hx_can_recv(dev, &f, NULL, 0), -EAGAIN);
    expect_state(dev, HX_CAN_STATE_ERROR_ACTIVE);
    assert_int_equal(hx_can_flush(dev, HX_CAN_FOREVER), 0);
    assert_int_equal(hx_can_send(dev, &b, 0), 0);
    assert_int_equal(F.n_written, 2);
    assert_int_equal(F.written[0].can_id, 0x201);
    assert_int_equal(F.written[1].can_id, 0x202);
}

/* The interface goes down while send waits for room in a full queue (the
 * back-off running, so no POLLOUT asked): POLLERR at once, every time, until
 * the error is read.  Send, then flush, return it after one poll each. */
static void test_socket_error_ends_the_wait(void **state)
{
    (void)state;
    hx_can *dev = open_dev(2, 0);
    F.write_default = ENOBUFS;
    hx_can_frame s1 = hx_test_frame_fill(0x601, 0, 8, 1);
    hx_can_frame s2 = hx_test_frame_fill(0x602, 0, 8, 2);
    hx_can_frame s3 = hx_test_frame_fill(0x603, 0, 8, 3);
    assert_int_equal(hx_can_send(dev, &s1, 0), 0);
    assert_int_equal(hx_can_send(dev, &s2, 0), 0);

    F.so_error = ENETDOWN;
    assert_int_equal(hx_can_send(dev, &s3, 10000), -ENETDOWN);
    assert_int_equal(F.poll_calls, 1);
    assert_int_equal(F.so_error, 0); /* read, so no later call sees it again */
    F.so_error = ENETDOWN;
    assert_int_equal(hx_can_flush(dev, HX_CAN_FOREVER), -ENETDOWN);
    assert_int_equal(F.poll_calls, 2);
    hx_can_stats st = stats_of(dev);
    assert_int_equal(st.tx_errors, 2);
    assert_int_equal(st.tx_rejected, 0);
    assert_int_equal(st.tx_pending, 2);
}

/* recv: a pending error comes from recvmsg() before any wait; a socket that
 * fails during the wait ends it, whatever poll() says. */
static void test_socket_failure_ends_recv(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame f;

    F.so_error = ENETDOWN;
    assert_int_equal(hx_can_recv(dev, &f, NULL, HX_CAN_FOREVER), -ENETDOWN);
    assert_int_equal(F.poll_calls, 0);
    F.poll_extra = POLLHUP;
    assert_int_equal(hx_can_recv(dev, &f, NULL, HX_CAN_FOREVER), -ENETDOWN);
    F.poll_extra = POLLNVAL;
    assert_int_equal(hx_can_recv(dev, &f, NULL, HX_CAN_FOREVER), -EBADF);
    F.poll_extra = POLLERR; /* and no error pending */
    assert_int_equal(hx_can_recv(dev, &f, NULL, HX_CAN_FOREVER), -EIO);
    assert_int_equal(F.poll_calls, 3);
    assert_int_equal(stats_of(dev).rx_errors, 4);
}

static void test_recv_timeout_sleeps_in_poll(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame f;
    uint64_t t0 = F.mono_ns;
    assert_int_equal(hx_can_recv(dev, &f, NULL, 1500), -EAGAIN);
    assert_int_equal(F.mono_ns - t0, 1500000u);
    assert_int_equal(F.poll_calls, 1);
}

/* A timeout longer than int64 nanoseconds (~292 years) is a wait that
 * long: poll is never asked to block forever (the fake fails then), and
 * the fake clock has run at least that far when the call gives up. */
static void test_recv_timeout_beyond_int64_ns_is_finite(void **state)
{
    (void)state;
    hx_can *dev = open_dev(8, 0);
    hx_can_frame f;
    uint64_t t0 = F.mono_ns;
    assert_int_equal(hx_can_recv(dev, &f, NULL, INT64_MAX), -EAGAIN);
    assert_true(F.mono_ns - t0 >= (uint64_t)INT64_MAX);
    assert_true(F.poll_calls <= 2);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(test_open_sets_up_socket, setup, teardown),
    cmocka_unit_test_setup_teardown(test_open_errors, setup, teardown),
    cmocka_unit_test_setup_teardown(test_no_kernel_timestamps_is_not_fatal, setup, teardown),
    cmocka_unit_test_setup_teardown(test_filters_translated, setup, teardown),
    cmocka_unit_test_setup_teardown(test_direct_write, setup, teardown),
    cmocka_unit_test_setup_teardown(test_enobufs_queues_by_priority, setup, teardown),
    cmocka_unit_test_setup_teardown(test_stale_pdo_replaced, setup, teardown),
    cmocka_unit_test_setup_teardown(test_full_queue_times_out_without_spinning, setup, teardown),
    cmocka_unit_test_setup_teardown(test_full_queue_still_replaces_pdo, setup, teardown),
    cmocka_unit_test_setup_teardown(test_eagain_retried_on_pollout, setup, teardown),
    cmocka_unit_test_setup_teardown(test_hard_write_errors, setup, teardown),
    cmocka_unit_test_setup_teardown(test_close_counts_queued_as_dropped, setup, teardown),
    cmocka_unit_test_setup_teardown(test_rx_timestamp_to_monotonic, setup, teardown),
    cmocka_unit_test_setup_teardown(test_rx_overflow_count, setup, teardown),
    cmocka_unit_test_setup_teardown(test_rx_overflow_count_wraps, setup, teardown),
    cmocka_unit_test_setup_teardown(test_rx_ctrunc_counted, setup, teardown),
    cmocka_unit_test_setup_teardown(test_error_frames_decoded, setup, teardown),
    cmocka_unit_test_setup_teardown(test_recv_timeout_sleeps_in_poll, setup, teardown),
    cmocka_unit_test_setup_teardown(test_recv_timeout_beyond_int64_ns_is_finite, setup, teardown),
    cmocka_unit_test_setup_teardown(test_bus_off_refuses_until_restart, setup, teardown),
    cmocka_unit_test_setup_teardown(test_socket_error_ends_the_wait, setup, teardown),
    cmocka_unit_test_setup_teardown(test_socket_failure_ends_recv, setup, teardown),
};

HX_TEST_MAIN("can_socketcan_fake", tests)
