#include "hexavis/drivers/can_socketcan.h"

#include "can_socketcan_sys.h"
#include "hexavis/status.h"

#include <errno.h>
#include <limits.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>

#define NO_DEADLINE UINT64_MAX
#define BACKOFF_MIN_NS 250000u  /* ENOBUFS back-off: ~2 frames at 1 Mbit/s */
#define BACKOFF_MAX_NS 4000000u /* a 10-frame qdisc empties in < 4 ms at 250 kbit/s */

/* ---- the Linux system-call table --------------------------------------- */

static int linux_ioctl(int fd, unsigned long request, void *arg)
{
    return ioctl(fd, request, arg);
}

static int linux_poll(struct pollfd *fds, nfds_t count, int64_t timeout_ns)
{
    struct timespec ts, *tsp = NULL;
    if (timeout_ns >= 0) {
        ts.tv_sec = (time_t)(timeout_ns / 1000000000);
        ts.tv_nsec = (long)(timeout_ns % 1000000000);
        tsp = &ts;
    }
    return ppoll(fds, count, tsp, NULL);
}

static uint64_t clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts); /* cannot fail for these clocks and a valid pointer */
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint64_t linux_mono_ns(void) { return clock_ns(CLOCK_MONOTONIC); }
static uint64_t linux_real_ns(void) { return clock_ns(CLOCK_REALTIME); }

const struct hx_can_socketcan_sys hx_can_socketcan_sys_linux = {
    .socket = socket,
    .ioctl = linux_ioctl,
    .setsockopt = setsockopt,
    .getsockopt = getsockopt,
    .bind = bind,
    .write = write,
    .recvmsg = recvmsg,
    .poll = linux_poll,
    .close = close,
    .mono_ns = linux_mono_ns,
    .real_ns = linux_real_ns,
};

/* ---- helpers ------------------------------------------------------------ */

static hx_can_socketcan *to_sc(hx_can *dev)
{
    return (hx_can_socketcan *)(void *)dev;
}

static uint64_t deadline_after(const hx_can_socketcan *sc, int64_t timeout_us)
{
    if (timeout_us < 0)
        return NO_DEADLINE;
    uint64_t now = sc->sys->mono_ns();
    uint64_t span = (uint64_t)timeout_us * 1000u;
    if (timeout_us > INT64_MAX / 1000 || span >= NO_DEADLINE - now)
        return NO_DEADLINE - 1u; /* finite, so the call still ends one day */
    return now + span;
}

static struct can_frame to_linux(const hx_can_frame *f)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id;
    if (f->flags & HX_CAN_FLAG_EFF)
        cf.can_id |= CAN_EFF_FLAG;
    if (f->flags & HX_CAN_FLAG_RTR)
        cf.can_id |= CAN_RTR_FLAG;
    cf.len = f->dlc;
    memcpy(cf.data, f->data, f->dlc);
    return cf;
}

/* One write.  0: written.  -EAGAIN: busy, try again later (ENOBUFS also arms
 * the back-off, because POLLOUT cannot tell when the qdisc has room).
 * Anything else: a real failure. */
static int write_frame(hx_can_socketcan *sc, const hx_can_frame *f)
{
    struct can_frame cf = to_linux(f);
    for (;;) {
        ssize_t n = sc->sys->write(sc->fd, &cf, sizeof cf);
        if (n == (ssize_t)sizeof cf) {
            sc->stats.tx_frames++;
            sc->backoff_ns = 0u;
            return 0;
        }
        int e = n < 0 ? errno : EIO; /* a short write of a CAN_RAW frame would be a kernel bug */
        if (e == EINTR)
            continue;
        if (e == EAGAIN || e == EWOULDBLOCK)
            return -EAGAIN;
        if (e == ENOBUFS) {
            sc->backoff_ns = sc->backoff_ns == 0u ? BACKOFF_MIN_NS
                             : sc->backoff_ns >= BACKOFF_MAX_NS / 2u ? BACKOFF_MAX_NS
                                                                      : 2u * sc->backoff_ns;
            sc->backoff_until_ns = sc->sys->mono_ns() + sc->backoff_ns;
            return -EAGAIN;
        }
        sc->stats.tx_errors++;
        return -e;
    }
}

/* Write queued frames in queue order until the queue is empty (0), the
 * kernel is busy (-EAGAIN) or a write fails (that frame is discarded and
 * counted; its error returned). */
static int drain(hx_can_socketcan *sc)
{
    hx_can_frame f;
    while (hx_can_txq_peek(&sc->txq, &f) == HX_OK) {
        if (sc->sys->mono_ns() < sc->backoff_until_ns)
            return -EAGAIN;
        int r = write_frame(sc, &f);
        if (r == -EAGAIN)
            return r;
        hx_can_txq_pop(&sc->txq, NULL);
        if (r != 0) {
            sc->stats.tx_dropped++;
            return r;
        }
    }
    return 0;
}

/* Drain from a path that cannot report a TX failure (recv): keep it for the
 * next send or flush. */
static void drain_deferring(hx_can_socketcan *sc)
{
    int r = drain(sc);
    if (r != 0 && r != -EAGAIN && sc->deferred_err == 0)
        sc->deferred_err = r;
}

static int take_deferred(hx_can_socketcan *sc)
{
    int r = sc->deferred_err;
    sc->deferred_err = 0;
    return r;
}

/* The socket's pending error, which poll() keeps reporting as POLLERR until
 * it is read.  POLLERR with none pending would mean something on the error
 * queue, which this driver never asks for and so never reads: -EIO, because
 * polling again would wake at once, for ever. */
static int pending_error(const hx_can_socketcan *sc)
{
    int err = 0;
    socklen_t len = sizeof err;
    if (sc->sys->getsockopt(sc->fd, SOL_SOCKET, SO_ERROR, &err, &len) != 0)
        return -errno;
    return err != 0 ? -err : -EIO;
}

/* Sleep in poll() until the socket is readable (want_rx), writable (frames
 * queued and no back-off running), the back-off ends, or the deadline.
 * Returns 0 (ready, timeout or signal: the caller looks again), or a
 * negative errno when the socket has failed: then every later poll() would
 * return at once, so the caller must stop. */
static int wait_io(hx_can_socketcan *sc, bool want_rx, uint64_t deadline)
{
    uint64_t now = sc->sys->mono_ns();
    uint64_t until = deadline;
    struct pollfd p = { .fd = sc->fd, .events = want_rx ? POLLIN : 0, .revents = 0 };

    if (hx_can_txq_count(&sc->txq) > 0u) {
        if (now >= sc->backoff_until_ns)
            p.events |= POLLOUT;
        else if (sc->backoff_until_ns < until)
            until = sc->backoff_until_ns;
    }
    /* a span beyond int64 (a timeout of ~292 years) waits that long, which
     * poll's negative "forever" is not */
    int64_t timeout_ns = until == NO_DEADLINE ? -1
                         : until <= now       ? 0
                         : until - now > (uint64_t)INT64_MAX ? INT64_MAX
                                                            : (int64_t)(until - now);
    int n = sc->sys->poll(&p, 1, timeout_ns);
    if (n < 0)
        return errno == EINTR ? 0 : -errno;
    if (n == 0)
        return 0;
    if (p.revents & POLLNVAL)
        return -EBADF;
    if (p.revents & POLLERR)
        return pending_error(sc); /* CAN_RAW's ENETDOWN when the interface goes down */
    if (p.revents & POLLHUP)
        return -ENETDOWN;
    return 0;
}

/* ---- error frames -------------------------------------------------------- */

static void set_state(hx_can_socketcan *sc, hx_can_bus_state s)
{
    if (s == HX_CAN_STATE_BUS_OFF && sc->state != HX_CAN_STATE_BUS_OFF)
        sc->stats.bus_off_count++;
    sc->state = s;
}

static void decode_error_frame(hx_can_socketcan *sc, const struct can_frame *cf)
{
    canid_t cls = cf->can_id & CAN_ERR_MASK;
    uint8_t ctrl = cf->len >= 2u ? cf->data[1] : 0u;

    sc->stats.bus_errors++;
#ifdef CAN_ERR_CNT
    if ((cls & CAN_ERR_CNT) && cf->len >= 8u)
        sc->counters = (hx_can_err_counters){ cf->data[6], cf->data[7], true };
#endif
    /* Weakest first so that the strongest news in one frame wins. */
    if (cls & CAN_ERR_RESTARTED)
        set_state(sc, HX_CAN_STATE_ERROR_ACTIVE);
    if (cls & CAN_ERR_CRTL) {
        if (ctrl & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW))
            sc->stats.ctrl_overflows++;
        if (ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
            set_state(sc, HX_CAN_STATE_ERROR_PASSIVE);
        else if (ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
            set_state(sc, HX_CAN_STATE_ERROR_WARNING);
        else if (ctrl & CAN_ERR_CRTL_ACTIVE)
            set_state(sc, HX_CAN_STATE_ERROR_ACTIVE);
    }
    if (cls & CAN_ERR_BUSOFF)
        set_state(sc, HX_CAN_STATE_BUS_OFF);
}

/* ---- receive --------------------------------------------------------------- */

/* Room for what the socket options ask the kernel to attach: one
 * SCM_TIMESTAMPING (three timespecs: software, legacy, raw hardware) and
 * one SO_RXQ_OVFL (uint32).  The union aligns it for struct cmsghdr. */
union rx_control {
    char buf[CMSG_SPACE(sizeof(struct scm_timestamping)) + CMSG_SPACE(sizeof(uint32_t))];
    struct cmsghdr align;
};

#define READ_AGAIN 1 /* read_one() consumed something that is not a data frame */

static int read_one(hx_can_socketcan *sc, hx_can_frame *frame, hx_can_rx_meta *meta)
{
    struct can_frame cf;
    struct iovec iov = { .iov_base = &cf, .iov_len = sizeof cf };
    union rx_control ctrl;
    struct msghdr msg;

    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl.buf;
    msg.msg_controllen = sizeof ctrl.buf;

    ssize_t n = sc->sys->recvmsg(sc->fd, &msg, MSG_DONTWAIT);
    if (n < 0) {
        int e = errno;
        if (e == EINTR)
            return READ_AGAIN;
        if (e == EAGAIN || e == EWOULDBLOCK)
            return -EAGAIN;
        sc->stats.rx_errors++;
        return -e;
    }
    uint64_t mono_a = sc->sys->mono_ns();
    uint64_t real_now = sc->sys->real_ns();
    uint64_t mono_b = sc->sys->mono_ns();

    if (n != (ssize_t)sizeof cf || (msg.msg_flags & MSG_TRUNC) || cf.len > HX_CAN_MAX_DLC) {
        sc->stats.rx_errors++;
        return READ_AGAIN;
    }
    if (msg.msg_flags & MSG_CTRUNC)
        sc->stats.rx_errors++; /* cannot happen with the buffer above; if it does, say so */

    bool have_ts = false;
    uint64_t ts_real = 0u;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET)
            continue;
        if (c->cmsg_type == SO_TIMESTAMPING && c->cmsg_len >= CMSG_LEN(sizeof(struct timespec))) {
            struct timespec sw; /* ts[0]: the software stamp */
            memcpy(&sw, CMSG_DATA(c), sizeof sw);
            if (sw.tv_sec != 0 || sw.tv_nsec != 0) {
                ts_real = (uint64_t)sw.tv_sec * 1000000000u + (uint64_t)sw.tv_nsec;
                have_ts = true;
            }
        } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(c), sizeof drops);
            /* Cumulative since the socket was made; unsigned difference survives the wrap. */
            sc->stats.rx_overflows += (uint32_t)(drops - sc->kernel_drops);
            sc->kernel_drops = drops;
        }
    }

    if (cf.can_id & CAN_ERR_FLAG) {
        decode_error_frame(sc, &cf);
        return READ_AGAIN;
    }

    memset(frame, 0, sizeof *frame);
    if (cf.can_id & CAN_EFF_FLAG) {
        frame->id = cf.can_id & CAN_EFF_MASK;
        frame->flags |= HX_CAN_FLAG_EFF;
    } else {
        frame->id = cf.can_id & CAN_SFF_MASK;
    }
    if (cf.can_id & CAN_RTR_FLAG)
        frame->flags |= HX_CAN_FLAG_RTR;
    frame->dlc = cf.len;
    memcpy(frame->data, cf.data, cf.len);

    uint64_t mono_mid = mono_a + (mono_b - mono_a) / 2u;
    uint64_t ts = mono_mid;
    if (have_ts) {
        uint64_t age = real_now > ts_real ? real_now - ts_real : 0u;
        ts = mono_mid > age ? mono_mid - age : 0u;
    }
    if (ts < sc->last_rx_ns)
        ts = sc->last_rx_ns;
    sc->last_rx_ns = ts;
    frame->timestamp_ns = ts;
    if (meta != NULL) {
        meta->wall_ns = have_ts ? ts_real : real_now;
        meta->hw_timestamp = have_ts;
        meta->bus_state = sc->state;
    }
    sc->stats.rx_frames++;
    return 0;
}

/* ---- ops ------------------------------------------------------------------- */

static int fail_open(hx_can_socketcan *sc, int err)
{
    sc->sys->close(sc->fd);
    sc->fd = -1;
    return err;
}

static int sc_open(hx_can *dev, const char *name)
{
    hx_can_socketcan *sc = to_sc(dev);
    const struct hx_can_socketcan_sys *sys = sc->sys;
    size_t len = strlen(name);
    struct ifreq ifr;
    int one = 1;

    if (len == 0u || len > HX_CAN_NAME_MAX || len >= sizeof ifr.ifr_name)
        return -EINVAL;
    if (sc->fd >= 0)
        return -EALREADY;

    sc->fd = sys->socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (sc->fd < 0) {
        int e = errno;
        sc->fd = -1;
        /* can.ko without can-raw.ko answers EPROTONOSUPPORT: the same fix. */
        return e == EPROTONOSUPPORT ? -EAFNOSUPPORT : -e;
    }

    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, name, len + 1u);
    if (sys->ioctl(sc->fd, SIOCGIFINDEX, &ifr) != 0)
        return fail_open(sc, -errno);
    int ifindex = ifr.ifr_ifindex;

    can_err_mask_t err_mask = CAN_ERR_MASK;
    if (sys->setsockopt(sc->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0)
        return fail_open(sc, -errno);
    if (sys->setsockopt(sc->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0)
        return fail_open(sc, -errno);
    int ts_flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
    /* Without kernel stamps frames are stamped when read (meta.hw_timestamp
     * says which), which is worse but no reason to refuse the bus. */
    (void)sys->setsockopt(sc->fd, SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof ts_flags);
    if (sc->rcvbuf_bytes > 0 &&
        sys->setsockopt(sc->fd, SOL_SOCKET, SO_RCVBUF, &sc->rcvbuf_bytes,
                        sizeof sc->rcvbuf_bytes) != 0)
        return fail_open(sc, -errno);

    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (sys->bind(sc->fd, (const struct sockaddr *)&addr, sizeof addr) != 0)
        return fail_open(sc, -errno);
    /* After bind, which is what refuses an interface that is not a CAN one
     * (ENODEV): a down eth0 is "not CAN", not "down". */
    if (sys->ioctl(sc->fd, SIOCGIFFLAGS, &ifr) != 0)
        return fail_open(sc, -errno);
    if (!(ifr.ifr_flags & IFF_UP))
        return fail_open(sc, -ENETDOWN);

    if (hx_can_txq_init(&sc->txq, &sc->txq_cfg, sc->txq_slots, sizeof sc->txq_slots) != HX_OK)
        return fail_open(sc, -EINVAL); /* capacity was checked by init: unreachable */
    memset(&sc->stats, 0, sizeof sc->stats);
    sc->state = HX_CAN_STATE_ERROR_ACTIVE;
    sc->counters = (hx_can_err_counters){ 0u, 0u, false };
    sc->kernel_drops = 0u;
    sc->last_rx_ns = 0u;
    sc->backoff_ns = 0u;
    sc->backoff_until_ns = 0u;
    sc->deferred_err = 0;
    return 0;
}

static int sc_close(hx_can *dev)
{
    hx_can_socketcan *sc = to_sc(dev);
    if (sc->fd < 0)
        return 0;
    hx_can_txq_clear(&sc->txq);
    sc->sys->close(sc->fd);
    sc->fd = -1;
    return 0;
}

static int sc_send(hx_can *dev, const hx_can_frame *frame, int64_t timeout_us)
{
    hx_can_socketcan *sc = to_sc(dev);

    if (!hx_can_txq_frame_valid(frame))
        return -EINVAL;
    if (sc->fd < 0)
        return -EBADF;
    if (sc->deferred_err != 0)
        return take_deferred(sc);
    if (sc->state == HX_CAN_STATE_BUS_OFF)
        return -ENETDOWN;

    uint64_t deadline = deadline_after(sc, timeout_us);
    int r = drain(sc);
    if (r == 0) {
        r = write_frame(sc, frame);
        if (r != -EAGAIN)
            return r;
    } else if (r != -EAGAIN) {
        return r;
    }
    for (;;) {
        if (hx_can_txq_push(&sc->txq, frame) == HX_OK)
            return 0;
        if (sc->sys->mono_ns() >= deadline) {
            sc->stats.tx_rejected++;
            return -ENOBUFS;
        }
        int w = wait_io(sc, false, deadline);
        if (w < 0) {
            sc->stats.tx_errors++;
            return w;
        }
        r = drain(sc);
        if (r != 0 && r != -EAGAIN)
            return r;
    }
}

static int sc_recv(hx_can *dev, hx_can_frame *frame, hx_can_rx_meta *meta, int64_t timeout_us)
{
    hx_can_socketcan *sc = to_sc(dev);

    if (sc->fd < 0)
        return -EBADF;
    uint64_t deadline = deadline_after(sc, timeout_us);
    for (;;) {
        if (hx_can_txq_count(&sc->txq) > 0u)
            drain_deferring(sc);
        int r = read_one(sc, frame, meta);
        if (r == READ_AGAIN)
            continue;
        if (r != -EAGAIN)
            return r;
        if (sc->sys->mono_ns() >= deadline)
            return -EAGAIN;
        int w = wait_io(sc, true, deadline);
        if (w < 0) {
            sc->stats.rx_errors++;
            return w;
        }
    }
}

static int sc_flush(hx_can *dev, int64_t timeout_us)
{
    hx_can_socketcan *sc = to_sc(dev);

    if (sc->fd < 0)
        return -EBADF;
    if (sc->deferred_err != 0)
        return take_deferred(sc);
    /* Only hx_can_recv() can learn of the restart, so waiting here could not end it. */
    if (sc->state == HX_CAN_STATE_BUS_OFF && hx_can_txq_count(&sc->txq) > 0u)
        return -ENETDOWN;
    uint64_t deadline = deadline_after(sc, timeout_us);
    for (;;) {
        int r = drain(sc);
        if (r != -EAGAIN)
            return r;
        if (sc->sys->mono_ns() >= deadline)
            return -ETIMEDOUT;
        int w = wait_io(sc, false, deadline);
        if (w < 0) {
            sc->stats.tx_errors++;
            return w;
        }
    }
}

static int sc_set_filters(hx_can *dev, const hx_can_filter *filters, size_t count)
{
    hx_can_socketcan *sc = to_sc(dev);
    struct can_filter kf[HX_CAN_SOCKETCAN_FILTERS_MAX];

    if (sc->fd < 0)
        return -EBADF;
    if (count > HX_CAN_SOCKETCAN_FILTERS_MAX)
        return -ENOSPC;
    for (size_t i = 0u; i < count; i++) {
        const hx_can_filter *f = &filters[i];
        kf[i].can_id = f->id & CAN_EFF_MASK;
        kf[i].can_mask = f->mask & CAN_EFF_MASK;
        if (f->flags & HX_CAN_FLAG_EFF)
            kf[i].can_id |= CAN_EFF_FLAG;
        if (f->flags & HX_CAN_FLAG_RTR)
            kf[i].can_id |= CAN_RTR_FLAG;
        if (f->flags_mask & HX_CAN_FLAG_EFF)
            kf[i].can_mask |= CAN_EFF_FLAG;
        if (f->flags_mask & HX_CAN_FLAG_RTR)
            kf[i].can_mask |= CAN_RTR_FLAG;
    }
    /* An empty list (NULL, 0) makes CAN_RAW deliver no data frame. */
    if (sc->sys->setsockopt(sc->fd, SOL_CAN_RAW, CAN_RAW_FILTER, count > 0u ? kf : NULL,
                            (socklen_t)(count * sizeof kf[0])) != 0)
        return -errno;
    return 0;
}

static int sc_get_state(hx_can *dev, hx_can_bus_state *state, hx_can_err_counters *counters)
{
    hx_can_socketcan *sc = to_sc(dev);
    *state = sc->state;
    if (counters != NULL)
        *counters = sc->counters;
    return 0;
}

static int sc_get_stats(hx_can *dev, hx_can_stats *stats)
{
    hx_can_socketcan *sc = to_sc(dev);
    hx_can_txq_stats q;

    hx_can_txq_get_stats(&sc->txq, &q);
    *stats = sc->stats;
    stats->tx_queued = q.pushed;
    stats->tx_replaced = q.replaced;
    stats->tx_dropped += q.discarded;
    stats->tx_pending = (uint32_t)hx_can_txq_count(&sc->txq);
    return 0;
}

static const hx_can_ops socketcan_ops = {
    .open = sc_open,
    .close = sc_close,
    .send = sc_send,
    .recv = sc_recv,
    .flush = sc_flush,
    .set_filters = sc_set_filters,
    .get_state = sc_get_state,
    .get_stats = sc_get_stats,
};

/* ---- public ------------------------------------------------------------------ */

void hx_can_socketcan_default_config(hx_can_socketcan_config *cfg)
{
    if (cfg == NULL)
        return;
    cfg->txq_capacity = 32u;
    cfg->rcvbuf_bytes = 0;
    cfg->sys = NULL;
}

int hx_can_socketcan_init(hx_can_socketcan *sc, const hx_can_socketcan_config *cfg)
{
    hx_can_socketcan_config def;

    if (cfg == NULL) {
        hx_can_socketcan_default_config(&def);
        cfg = &def;
    }
    if (sc == NULL || cfg->txq_capacity == 0u || cfg->txq_capacity > HX_CAN_SOCKETCAN_TXQ_MAX ||
        cfg->rcvbuf_bytes < 0)
        return -EINVAL;
    memset(sc, 0, sizeof *sc);
    sc->dev.ops = &socketcan_ops;
    sc->sys = cfg->sys != NULL ? cfg->sys : &hx_can_socketcan_sys_linux;
    sc->fd = -1;
    sc->rcvbuf_bytes = cfg->rcvbuf_bytes;
    hx_can_txq_default_config(&sc->txq_cfg);
    sc->txq_cfg.capacity = cfg->txq_capacity;
    /* An empty queue from the start, so that stats and close work before open. */
    hx_can_txq_init(&sc->txq, &sc->txq_cfg, sc->txq_slots, sizeof sc->txq_slots);
    return 0;
}

int hx_can_socketcan_fd(const hx_can_socketcan *sc)
{
    return sc == NULL ? -1 : sc->fd;
}

const char *hx_can_socketcan_strerror(int err, const char *ifname, char *buf, size_t size)
{
    const char *n = ifname != NULL ? ifname : "CAN";

    if (buf == NULL || size == 0u)
        return "";
    if (err == INT_MIN) { /* not an errno, and -err would overflow */
        snprintf(buf, size, "%s: unknown error %d", n, err);
        return buf;
    }
    switch (-err) {
    case 0:
        snprintf(buf, size, "%s: ok", n);
        break;
    case ENODEV:
        snprintf(buf, size,
                 "%s: no such CAN interface (list them with `ip -details link show type can`; "
                 "a virtual one: `ip link add dev %s type vcan && ip link set %s up`)",
                 n, n, n);
        break;
    case ENETDOWN:
        snprintf(buf, size,
                 "%s: interface is down or the controller is bus-off (`ip link set %s up`; a "
                 "real controller needs its bitrate first, e.g. `ip link set %s type can "
                 "bitrate 1000000 restart-ms 100`)",
                 n, n, n);
        break;
    case EPERM:
    case EACCES:
        snprintf(buf, size,
                 "%s: permission denied opening a CAN_RAW socket (a security policy, seccomp "
                 "filter or container forbids it; %s)",
                 n, strerror(-err));
        break;
    case EAFNOSUPPORT:
        snprintf(buf, size,
                 "%s: this kernel has no SocketCAN (CONFIG_CAN and CONFIG_CAN_RAW; try "
                 "`modprobe can_raw`, and `modprobe vcan` for a virtual bus)",
                 n);
        break;
    case ENOBUFS:
        snprintf(buf, size,
                 "%s: transmit queue full: the bus is overloaded, unplugged, or no other node "
                 "acknowledges (a longer kernel queue: `ip link set %s txqueuelen 100`)",
                 n, n);
        break;
    case EINVAL:
        snprintf(buf, size, "%s: invalid argument (interface name longer than %u characters, or "
                            "a malformed frame)", n, HX_CAN_NAME_MAX);
        break;
    case EBADF:
        snprintf(buf, size, "%s: device is not open", n);
        break;
    default:
        snprintf(buf, size, "%s: %s", n, strerror(-err));
        break;
    }
    return buf;
}
