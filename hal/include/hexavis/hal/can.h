/**
 * @file can.h
 * @brief CAN controller interface: open by name, send and receive classic
 *        frames with timeouts, acceptance filters, bus state, statistics.
 *
 * A CAN device is any struct whose first member is an hx_can.  The driver's
 * struct is the caller's memory (a local, a static or a member of a bigger
 * struct), so the interface itself never allocates:
 *
 *     hx_can_socketcan sc;                      // hexavis/drivers/can_socketcan.h
 *     hx_can_socketcan_config cfg;
 *     hx_can_socketcan_default_config(&cfg);
 *     hx_can_socketcan_init(&sc, &cfg);
 *     hx_can *can = &sc.dev;
 *     int err = hx_can_open(can, "can0");
 *
 * The same calls then work on every implementation (SocketCAN, the
 * in-process virtual bus, a board's controller).
 *
 * Every call returns 0 or a negative errno (the codes are the interface,
 * hence <errno.h>).  An op left NULL makes its wrapper return -ENOSYS, so a
 * driver only fills in what its hardware can do.  One device is used by one
 * thread at a time.
 *
 * Times: hx_can_frame.timestamp_ns of a received frame is on the monotonic
 * clock (the one of hx_clock_now_ns() for the POSIX clock); a wall-clock
 * time, where the driver has one, is kept apart in hx_can_rx_meta.wall_ns.
 */
#ifndef HEXAVIS_HAL_CAN_H
#define HEXAVIS_HAL_CAN_H

#include <errno.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hexavis/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

/** timeout_us value: wait as long as it takes (so does any negative
 *  timeout_us; a positive one longer than the clock can count, ~292 years,
 *  is a wait that long, not forever). */
#define HX_CAN_FOREVER (-1)

/** Longest interface name hx_can_open() accepts, without the terminating NUL. */
#define HX_CAN_NAME_MAX 15u

/**
 * Fault confinement state of the controller (ISO 11898-1 §12.1.4), worst
 * last so that states can be compared with `>=`.
 */
typedef enum hx_can_bus_state {
    HX_CAN_STATE_ERROR_ACTIVE = 0,  /**< both error counters < 96: normal */
    HX_CAN_STATE_ERROR_WARNING = 1, /**< a counter reached 96: the bus is noisy */
    HX_CAN_STATE_ERROR_PASSIVE = 2, /**< a counter reached 128: passive error flags only */
    HX_CAN_STATE_BUS_OFF = 3        /**< TX counter passed 255: the node is off the bus */
} hx_can_bus_state;

/** The controller's error counters. */
typedef struct hx_can_err_counters {
    uint16_t tx_errors; /**< transmit error counter (TEC) */
    uint16_t rx_errors; /**< receive error counter (REC) */
    bool valid;         /**< false when the driver has not learnt them yet */
} hx_can_err_counters;

/**
 * An acceptance filter.  A frame passes when
 * `((frame.id ^ id) & mask) == 0` and `((frame.flags ^ flags) & flags_mask) == 0`
 * (only HX_CAN_FLAG_EFF and HX_CAN_FLAG_RTR are meaningful in flags_mask).
 * A frame passes a list when it passes any filter in it.
 * Exactly one 11-bit data COB-ID `c`:
 * `{ c, HX_CAN_SFF_MASK, 0, HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR }`.
 */
typedef struct hx_can_filter {
    uint32_t id;        /**< identifier bits to compare */
    uint32_t mask;      /**< which identifier bits must equal id's */
    uint8_t flags;      /**< expected HX_CAN_FLAG_EFF / HX_CAN_FLAG_RTR bits */
    uint8_t flags_mask; /**< which of those flags must equal flags' */
} hx_can_filter;

/** @return true when frame passes filter (see hx_can_filter). */
static inline bool hx_can_filter_match(const hx_can_filter *filter, const hx_can_frame *frame)
{
    uint8_t fm = (uint8_t)(filter->flags_mask & (HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR));
    return ((frame->id ^ filter->id) & filter->mask) == 0u &&
           ((frame->flags ^ filter->flags) & fm) == 0u;
}

/** What a driver knows about a received frame besides the frame. */
typedef struct hx_can_rx_meta {
    uint64_t wall_ns;           /**< receive time on the wall clock (ns since 1970, UTC); 0 if unknown */
    bool hw_timestamp;          /**< timestamp_ns was taken when the frame arrived (by the kernel or
                                     the controller), not when the driver read it */
    hx_can_bus_state bus_state; /**< bus state when the frame was read */
} hx_can_rx_meta;

/**
 * Counters since hx_can_open(); hx_can_open() resets them.  All count
 * frames unless said otherwise.
 */
typedef struct hx_can_stats {
    uint64_t tx_frames;       /**< handed to the bus (kernel or controller) */
    uint64_t rx_frames;       /**< data frames returned by hx_can_recv() */
    uint64_t tx_queued;       /**< accepted by hx_can_send() into the driver's TX queue because the
                                   bus side was busy (sent later, replaced, or counted in tx_dropped) */
    uint64_t tx_replaced;     /**< queued PDOs overwritten by a newer frame with the same COB-ID */
    uint64_t tx_rejected;     /**< refused by hx_can_send() (queue full, injected fault) */
    uint64_t tx_dropped;      /**< accepted, then discarded: write error while draining, or close */
    uint64_t tx_errors;       /**< write failures other than "busy" (events, not frames) */
    uint64_t rx_overflows;    /**< lost because a receive queue was full (kernel socket queue:
                                   SO_RXQ_OVFL; virtual endpoint queue) */
    uint64_t ctrl_overflows;  /**< error frames reporting a controller RX/TX buffer overflow (events) */
    uint64_t rx_errors;       /**< read failures and truncated control data (events) */
    uint64_t bus_errors;      /**< error frames received (protocol, ACK, arbitration, state...) */
    uint64_t bus_off_count;   /**< transitions into HX_CAN_STATE_BUS_OFF */
    uint32_t tx_pending;      /**< frames in the driver's TX queue now */
} hx_can_stats;

typedef struct hx_can hx_can;

/** Operations of a CAN driver; see the wrappers below for their contracts. */
typedef struct hx_can_ops {
    int (*open)(hx_can *dev, const char *name);
    int (*close)(hx_can *dev);
    int (*send)(hx_can *dev, const hx_can_frame *frame, int64_t timeout_us);
    int (*recv)(hx_can *dev, hx_can_frame *frame, hx_can_rx_meta *meta, int64_t timeout_us);
    int (*flush)(hx_can *dev, int64_t timeout_us);
    int (*set_filters)(hx_can *dev, const hx_can_filter *filters, size_t count);
    int (*get_state)(hx_can *dev, hx_can_bus_state *state, hx_can_err_counters *counters);
    int (*get_stats)(hx_can *dev, hx_can_stats *stats);
} hx_can_ops;

/** The handle: the first member of every driver's device struct. */
struct hx_can {
    const hx_can_ops *ops;
};

/**
 * @brief Attach the device to a bus or interface by name ("can0", "vcan0").
 *
 * After open the device receives every frame (no filter), its statistics are
 * zero and its bus state is error-active until the bus says otherwise.
 * @param dev the device, initialised by its driver's init function
 * @param name interface name, at most HX_CAN_NAME_MAX characters
 * @retval 0 success
 * @retval -EINVAL dev or name is NULL, or name is empty or too long
 * @retval -EALREADY the device is already open
 * @retval -ENODEV no interface has that name, or it is not a CAN interface
 * @retval -ENETDOWN the interface exists but is down
 * @retval -EPERM, -EACCES the process may not open it
 * @retval -EAFNOSUPPORT the system has no CAN support
 * @retval -ENOSYS the driver has no open op
 * @retval other a negative errno from the driver's system (see the driver)
 */
static inline int hx_can_open(hx_can *dev, const char *name)
{
    if (dev == NULL || dev->ops == NULL || name == NULL)
        return -EINVAL;
    if (dev->ops->open == NULL)
        return -ENOSYS;
    return dev->ops->open(dev, name);
}

/**
 * @brief Detach the device.  Frames still in the driver's TX queue are
 *        discarded and counted in tx_dropped (call hx_can_flush() first to
 *        send them); statistics stay readable until the next open.
 * @param dev the device
 * @retval 0 success, also when the device was not open
 * @retval -EINVAL dev is NULL
 * @retval -ENOSYS the driver has no close op
 */
static inline int hx_can_close(hx_can *dev)
{
    if (dev == NULL || dev->ops == NULL)
        return -EINVAL;
    if (dev->ops->close == NULL)
        return -ENOSYS;
    return dev->ops->close(dev);
}

/**
 * @brief Send a frame, or queue it in the driver when the bus side is busy.
 *
 * A driver with a TX queue (see hexavis/can_txq.h) orders what waits in it
 * NMT, SYNC, EMCY, TIME, PDO, heartbeat, SDO, other, and a PDO that finds an
 * older one with the same COB-ID still waiting replaces it (tx_replaced), so
 * stale process data never goes out.  Queued frames leave when the bus side
 * is ready again, during later hx_can_send(), hx_can_recv() or
 * hx_can_flush() calls.  When the queue is full the call waits up to
 * timeout_us for room; it never drops a frame silently.
 * @param dev the device
 * @param frame the frame; timestamp_ns is ignored
 * @param timeout_us how long to wait for room in the queue: 0 not at all,
 *        HX_CAN_FOREVER without limit
 * @retval 0 the frame was sent, or queued to be sent
 * @retval -EINVAL dev or frame is NULL, or the frame is malformed (dlc > 8,
 *         identifier beyond 11/29 bits, HX_CAN_FLAG_ERR set)
 * @retval -EBADF the device is not open
 * @retval -ENOBUFS no room for the frame within timeout_us (counted in
 *         tx_rejected); the frame was not queued
 * @retval -ENETDOWN the interface is down, or the controller is bus-off by
 *         the state the driver last read (hx_can_get_state()); the frame
 *         was not queued
 * @retval -ENOSYS the driver has no send op
 * @retval other a negative errno of a failed write, or of a socket found
 *         failed while waiting for room (counted in tx_errors; a fault
 *         injected into the virtual bus counts in tx_rejected instead);
 *         the frame was not queued.  A write error on a frame queued earlier
 *         discards that frame (tx_dropped) and is returned by the next
 *         hx_can_send() or hx_can_flush(), which then does nothing else.
 */
static inline int hx_can_send(hx_can *dev, const hx_can_frame *frame, int64_t timeout_us)
{
    if (dev == NULL || dev->ops == NULL || frame == NULL)
        return -EINVAL;
    if (dev->ops->send == NULL)
        return -ENOSYS;
    return dev->ops->send(dev, frame, timeout_us);
}

/**
 * @brief Receive one data frame.
 *
 * Error frames never come out of here: the driver decodes them into the bus
 * state and counters (hx_can_get_state()) and keeps waiting.
 * @param dev the device
 * @param[out] frame the frame; timestamp_ns is its receive time on the
 *        monotonic clock, never earlier than the previous frame's
 * @param[out] meta wall-clock time and more; may be NULL
 * @param timeout_us how long to wait: 0 not at all, HX_CAN_FOREVER without
 *        limit.  A driver that cannot block (the in-process virtual bus)
 *        returns -EAGAIN at once.
 * @retval 0 a frame was received
 * @retval -EINVAL dev or frame is NULL
 * @retval -EBADF the device is not open
 * @retval -EAGAIN no data frame arrived within timeout_us
 * @retval -ENETDOWN the interface went down
 * @retval -ENOSYS the driver has no recv op
 * @retval other a negative errno of a failed read, or of a socket found
 *         failed while waiting (counted in rx_errors)
 */
static inline int hx_can_recv(hx_can *dev, hx_can_frame *frame, hx_can_rx_meta *meta,
                              int64_t timeout_us)
{
    if (dev == NULL || dev->ops == NULL || frame == NULL)
        return -EINVAL;
    if (dev->ops->recv == NULL)
        return -ENOSYS;
    return dev->ops->recv(dev, frame, meta, timeout_us);
}

/**
 * @brief Wait until the driver's TX queue is empty (every accepted frame
 *        handed to the bus side).
 * @param dev the device
 * @param timeout_us how long to wait: 0 not at all, HX_CAN_FOREVER without limit
 * @retval 0 the queue is empty
 * @retval -EINVAL dev is NULL
 * @retval -EBADF the device is not open
 * @retval -ETIMEDOUT frames are still queued after timeout_us
 * @retval -ENETDOWN frames are queued and the controller is bus-off by the
 *         state the driver last read (hx_can_get_state()); they stay queued
 * @retval -ENOSYS the driver has no TX queue
 * @retval other a write or socket error, as for hx_can_send()
 */
static inline int hx_can_flush(hx_can *dev, int64_t timeout_us)
{
    if (dev == NULL || dev->ops == NULL)
        return -EINVAL;
    if (dev->ops->flush == NULL)
        return -ENOSYS;
    return dev->ops->flush(dev, timeout_us);
}

/**
 * @brief Replace the acceptance filters; only frames that pass one of them
 *        are received.  Error frames are not subject to them.
 * @param dev the device (open)
 * @param filters the list, copied; may be NULL when count is 0
 * @param count number of filters; 0 receives no data frame at all
 * @retval 0 success
 * @retval -EINVAL dev is NULL, or filters is NULL with count > 0
 * @retval -EBADF the device is not open
 * @retval -ENOSPC more filters than the driver can hold
 * @retval -ENOSYS the driver cannot filter
 * @retval other a negative errno from the driver's system (SocketCAN: of
 *         setsockopt(), such as -ENOMEM)
 */
static inline int hx_can_set_filters(hx_can *dev, const hx_can_filter *filters, size_t count)
{
    if (dev == NULL || dev->ops == NULL || (filters == NULL && count > 0u))
        return -EINVAL;
    if (dev->ops->set_filters == NULL)
        return -ENOSYS;
    return dev->ops->set_filters(dev, filters, count);
}

/**
 * @brief The bus state and error counters as the driver last read them from
 *        the bus.  A driver that learns them from error frames (SocketCAN)
 *        reads those in hx_can_recv(), so the state is only as recent as the
 *        last receive: a restart after bus-off shows only once it is read.
 * @param dev the device
 * @param[out] state the bus state
 * @param[out] counters the error counters; may be NULL
 * @retval 0 success
 * @retval -EINVAL dev or state is NULL
 * @retval -ENOSYS the driver does not know the bus state
 */
static inline int hx_can_get_state(hx_can *dev, hx_can_bus_state *state,
                                   hx_can_err_counters *counters)
{
    if (dev == NULL || dev->ops == NULL || state == NULL)
        return -EINVAL;
    if (dev->ops->get_state == NULL)
        return -ENOSYS;
    return dev->ops->get_state(dev, state, counters);
}

/**
 * @brief The device's counters since hx_can_open().
 * @param dev the device
 * @param[out] stats the counters
 * @retval 0 success
 * @retval -EINVAL dev or stats is NULL
 * @retval -ENOSYS the driver keeps no statistics
 */
static inline int hx_can_get_stats(hx_can *dev, hx_can_stats *stats)
{
    if (dev == NULL || dev->ops == NULL || stats == NULL)
        return -EINVAL;
    if (dev->ops->get_stats == NULL)
        return -ENOSYS;
    return dev->ops->get_stats(dev, stats);
}

/** @return a short English name for a bus state ("error-active", ...). */
static inline const char *hx_can_bus_state_str(hx_can_bus_state state)
{
    switch (state) {
    case HX_CAN_STATE_ERROR_ACTIVE: return "error-active";
    case HX_CAN_STATE_ERROR_WARNING: return "error-warning";
    case HX_CAN_STATE_ERROR_PASSIVE: return "error-passive";
    case HX_CAN_STATE_BUS_OFF: return "bus-off";
    }
    return "unknown";
}

#ifdef __cplusplus
}
#endif
#endif
