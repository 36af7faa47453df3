/**
 * @file can_socketcan.h
 * @brief hx_can on Linux SocketCAN: a CAN_RAW socket bound to one interface
 *        (can0, vcan0).
 *
 * What the driver sets up on hx_can_open():
 * - non-blocking socket; every wait is a poll() with the caller's timeout,
 *   never a busy loop;
 * - CAN_RAW_ERR_FILTER with every error class: error frames are decoded into
 *   hx_can_get_state() (CAN_ERR_CRTL warning / passive / active-again,
 *   CAN_ERR_BUSOFF, CAN_ERR_RESTARTED; error counters when the kernel flags
 *   them with CAN_ERR_CNT) and the bus_errors / ctrl_overflows counters, and
 *   are never returned as data;
 * - SO_RXQ_OVFL: the kernel's count of frames dropped because the socket's
 *   receive queue was full arrives with each frame read and feeds
 *   rx_overflows.  The kernel reports it on the next frame queued after a
 *   drop, so a burst lost while the queue is full shows up when the first
 *   frame after it is read.  The control buffer has room for
 *   struct scm_timestamping (three timespecs) and the uint32 counter, and
 *   MSG_CTRUNC is checked (counted in rx_errors) rather than assumed away;
 * - SO_TIMESTAMPING with software RX stamps (SOF_TIMESTAMPING_RX_SOFTWARE |
 *   SOF_TIMESTAMPING_SOFTWARE): the kernel stamps the frame when the
 *   interface hands it to the network stack.
 *
 * Timestamps.  The kernel stamps skbs on CLOCK_REALTIME, whichever socket
 * option asks for them (SO_TIMESTAMP_NEW / SO_TIMESTAMPING_NEW only widen
 * time_t to 64 bits for y2038; they do not change the clock).  The driver
 * converts each stamp to CLOCK_MONOTONIC right after recvmsg(): it reads
 * monotonic, realtime, monotonic, takes the frame's age as realtime minus
 * the stamp, and subtracts it from the midpoint of the two monotonic reads.
 * Both clocks run at the same NTP-disciplined rate, so the error is half the
 * spread of the two monotonic reads (well under a microsecond with the vDSO)
 * unless the wall clock is stepped between the kernel's stamp and the read;
 * a negative age is taken as 0 and a stamp earlier than the previous frame's
 * is raised to it, so timestamp_ns never goes backwards.  The raw realtime
 * stamp is returned apart, in hx_can_rx_meta.wall_ns.  If the kernel gives
 * no stamp, the time of the read is used and hx_can_rx_meta.hw_timestamp is
 * false.
 *
 * Transmit.  A frame is written at once when nothing is queued.  When the
 * kernel says "busy" it goes into the driver's hx_can_txq (see
 * hexavis/can_txq.h: NMT, SYNC, EMCY, TIME, PDO, heartbeat, SDO, other; a
 * waiting PDO replaced by a newer one with the same COB-ID).  EAGAIN means
 * the socket's send buffer is full and poll()'s POLLOUT says when it has
 * room.  ENOBUFS means the interface's queue (qdisc, txqueuelen) is full,
 * which POLLOUT does not track, so the driver then waits a back-off of
 * 0.25 ms doubling to 4 ms before trying again, instead of spinning on a
 * POLLOUT that is always set.  The queue drains during hx_can_send(),
 * hx_can_recv() and hx_can_flush(); when it is full hx_can_send() waits up
 * to its timeout and then returns -ENOBUFS.
 *
 * Bus-off.  The bus state is what the last error frame read said, and error
 * frames are read by hx_can_recv().  From a CAN_ERR_BUSOFF until a frame
 * that says the controller is back (CAN_ERR_RESTARTED after the interface's
 * restart-ms or `ip link set can0 type can restart`), hx_can_send() returns
 * -ENETDOWN without queueing, and hx_can_flush() too while frames are
 * queued: they stay queued, and hx_can_recv() keeps offering them to the
 * kernel.  A program that only sends must keep calling hx_can_recv() to see
 * the restart.
 *
 * Socket errors.  When the interface goes down CAN_RAW sets a pending error
 * on the socket (ENETDOWN; ENODEV when it is removed), and poll() reports
 * POLLERR until it is read.  A wait in hx_can_send(), hx_can_recv() or
 * hx_can_flush() that wakes with POLLERR reads it (SO_ERROR) and returns
 * it; POLLHUP returns -ENETDOWN, POLLNVAL -EBADF, and POLLERR with no error
 * pending -EIO, so that no wait spins on a socket that stays ready.  These
 * count in tx_errors (send, flush) or rx_errors (recv), like a failed write
 * or read.
 *
 * Open errors and what they mean, as hx_can_socketcan_strerror() words them:
 * -ENODEV no such interface or not a CAN one, -ENETDOWN the interface is
 * down, -EPERM / -EACCES not allowed, -EAFNOSUPPORT the kernel has no
 * CAN / CAN_RAW support.
 *
 * The device struct is the caller's (no heap); its members are private.
 */
#ifndef HEXAVIS_DRIVERS_CAN_SOCKETCAN_H
#define HEXAVIS_DRIVERS_CAN_SOCKETCAN_H

#include "hexavis/can_txq.h"
#include "hexavis/hal/can.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HX_CAN_SOCKETCAN_TXQ_MAX 256u    /**< largest txq_capacity */
#define HX_CAN_SOCKETCAN_FILTERS_MAX 512u /**< CAN_RAW_FILTER_MAX of the kernel */

/* The system calls the driver makes; drivers/can_socketcan_sys.h. */
struct hx_can_socketcan_sys;

typedef struct hx_can_socketcan_config {
    size_t txq_capacity; /**< frames the TX queue holds, 1..HX_CAN_SOCKETCAN_TXQ_MAX; default 32 */
    int rcvbuf_bytes;    /**< SO_RCVBUF to ask for; 0 (default) keeps the kernel's.  The kernel
                              doubles the value and enforces a minimum of a few frames */
    const struct hx_can_socketcan_sys *sys; /**< NULL (default): Linux.  Tests pass a fake */
} hx_can_socketcan_config;

/** The device; `dev` is its hx_can handle. */
typedef struct hx_can_socketcan {
    hx_can dev;
    /* private */
    const struct hx_can_socketcan_sys *sys;
    int fd;
    int rcvbuf_bytes;
    hx_can_txq txq;
    hx_can_txq_config txq_cfg;
    hx_can_txq_slot txq_slots[HX_CAN_SOCKETCAN_TXQ_MAX];
    hx_can_stats stats;
    hx_can_bus_state state;
    hx_can_err_counters counters;
    uint32_t kernel_drops;
    uint64_t last_rx_ns;
    uint64_t backoff_ns;
    uint64_t backoff_until_ns;
    int deferred_err;
} hx_can_socketcan;

/** @brief Fill cfg with the defaults. */
void hx_can_socketcan_default_config(hx_can_socketcan_config *cfg);

/**
 * @brief Make sc a closed SocketCAN device; then hx_can_open(&sc->dev, "can0").
 * @param sc the device
 * @param cfg settings; NULL for the defaults
 * @retval 0 success
 * @retval -EINVAL sc is NULL, or txq_capacity or rcvbuf_bytes is out of range
 */
int hx_can_socketcan_init(hx_can_socketcan *sc, const hx_can_socketcan_config *cfg);

/**
 * @brief The socket, for an event loop that wants to poll() it for POLLIN
 *        next to other descriptors (then call hx_can_recv() with timeout 0).
 * @return the file descriptor, or -1 when the device is not open
 */
int hx_can_socketcan_fd(const hx_can_socketcan *sc);

/**
 * @brief Word an error from this driver for a person, naming the interface
 *        and, for the usual setup mistakes, the command that fixes them.
 * @param err a negative errno returned by an hx_can call on this driver
 * @param ifname the interface name (NULL: "CAN")
 * @param buf where to write the message
 * @param size its size in bytes (the message is cut to fit)
 * @return buf, or "" when buf is NULL or size is 0
 */
const char *hx_can_socketcan_strerror(int err, const char *ifname, char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
