/*
 * The system calls of the SocketCAN driver, as a table a test can replace
 * (hx_can_socketcan_config.sys) to drive the driver's TX queue, retry and
 * receive paths without a CAN socket.  Internal to drivers/ and its tests.
 *
 * Every entry behaves like the call it is named after: -1 with errno set on
 * failure.  poll() takes its timeout in nanoseconds (negative: forever) so
 * that sub-millisecond deadlines survive; the Linux table implements it
 * with ppoll().  The clocks cannot fail.
 */
#ifndef HEXAVIS_DRIVERS_CAN_SOCKETCAN_SYS_H
#define HEXAVIS_DRIVERS_CAN_SOCKETCAN_SYS_H

#include <poll.h>
#include <stdint.h>
#include <sys/socket.h>
#include <sys/types.h>

struct hx_can_socketcan_sys {
    int (*socket)(int domain, int type, int protocol);
    int (*ioctl)(int fd, unsigned long request, void *arg); /* SIOCGIFINDEX, SIOCGIFFLAGS */
    int (*setsockopt)(int fd, int level, int name, const void *value, socklen_t len);
    int (*getsockopt)(int fd, int level, int name, void *value, socklen_t *len); /* SO_ERROR */
    int (*bind)(int fd, const struct sockaddr *addr, socklen_t len);
    ssize_t (*write)(int fd, const void *buf, size_t len);
    ssize_t (*recvmsg)(int fd, struct msghdr *msg, int flags);
    int (*poll)(struct pollfd *fds, nfds_t count, int64_t timeout_ns);
    int (*close)(int fd);
    uint64_t (*mono_ns)(void); /* CLOCK_MONOTONIC */
    uint64_t (*real_ns)(void); /* CLOCK_REALTIME */
};

/** The real thing, used when the configuration names none. */
extern const struct hx_can_socketcan_sys hx_can_socketcan_sys_linux;

#endif
