# Firmware-like programs.  A program is a path NAME in PROGRAMS, built to
# build/<variant>/NAME from NAME_SRCS, with the archives in NAME_LIBS and the
# system libraries in NAME_LDLIBS (set those with "=": the link flags are
# defined after this file is included).
PROGRAMS +=
# The plate pose from stereo images (apps/vision/pipeline.h); --help.
PROGRAMS += apps/hx-pose
apps/hx-pose_SRCS := apps/hx-pose-src/main.c
apps/hx-pose_LIBS = $(VISION_A)
apps/hx-pose_LDLIBS = $(VISION_LDLIBS)
# The hybrid controller: six CiA 402 drives in CST, fixed-step PIDs from its own
# SYNC, the vision outer loop in a thread of its own (apps/hexa-ctl.ini);
# --help.  It links the simulator's library for the simulated camera
# (sim/camera_truth.h), one of its three camera drivers.
PROGRAMS += apps/hexa-ctl
apps/hexa-ctl_SRCS := apps/hexa-ctl-src/main.c apps/hexa-ctl-src/config.c \
	apps/hexa-ctl-src/sequencer.c apps/hexa-ctl-src/stop.c apps/hexa-ctl-src/vision_worker.c
apps/hexa-ctl_LIBS = $(VISION_A) $(SIM_A)
apps/hexa-ctl_LDLIBS = $(SIM_LDLIBS) -lpthread
