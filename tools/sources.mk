# Host utilities written in C (the scripts in tools/ need no build).
# Same scheme as apps/sources.mk.
PROGRAMS +=
PROGRAMS += tools/hx-workspace
tools/hx-workspace_SRCS := tools/hx-workspace.c
# (hx-co's sources are not in tools/hx-co/: the objects would go to
# $(B)/tools/hx-co/, the path of the program itself.)
PROGRAMS += tools/hx-co
tools/hx-co_SRCS := tools/hx-co-src/main.c tools/hx-co-src/parse.c tools/hx-co-src/decode.c
# Stereo calibration and the camera->robot transform (apps/vision/calib.h).
PROGRAMS += tools/hx-calib
tools/hx-calib_SRCS := tools/hx-calib-src/main.c
# "=": the link flags are defined after this file is included.
tools/hx-calib_LIBS = $(VISION_A)
tools/hx-calib_LDLIBS = $(VISION_LDLIBS)
# Renders a simulated stereo pair (sim/render.h) for a pose or the simulator's
# truth; "=": the link flags are defined after this file is included.
PROGRAMS += tools/hx-render
tools/hx-render_SRCS := tools/hx-render-src/main.c
tools/hx-render_LIBS = $(VISION_A) $(SIM_A)
tools/hx-render_LDLIBS = $(SIM_LDLIBS)
