# The host vision pipeline shared by the pose tool, the controller and the
# calibration tool: OpenCV and AprilTag behind a C API (C++ only in thin
# wrappers), built into libhexavis_vision.a.  Programs add $(VISION_A) to
# NAME_LIBS and $(VISION_LDLIBS) to NAME_LDLIBS; unit tests named
# tests/unit/test_vision_<area>.c are linked with it.
VISION_SRCS +=
VISION_SRCS += apps/vision/camera_cv.cpp
VISION_SRCS += apps/vision/detect_config.c
VISION_SRCS += apps/vision/detect_cv.cpp
VISION_SRCS += apps/vision/calib.c
VISION_SRCS += apps/vision/calib_cv.cpp
VISION_SRCS += apps/vision/pipeline.c
VISION_SRCS += apps/vision/video_cv.cpp
