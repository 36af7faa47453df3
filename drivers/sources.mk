# Host drivers (Linux and in-process virtual ones) implementing hal/:
# libhexavis_drivers.a, linked into apps, the simulator and host tests.
DRV_SRCS +=
DRV_SRCS += drivers/can_virtual.c
DRV_SRCS += drivers/can_socketcan.c
DRV_SRCS += drivers/clock_posix.c
DRV_SRCS += drivers/host_file.c
DRV_SRCS += drivers/host_out.c
DRV_SRCS += drivers/host_args.c
