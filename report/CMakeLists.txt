# Pictures of a run (PNG charts, camera overlays): see charts.h and frame_overlay.h.
mocap_add_library(report SRCS charts.cc frame_overlay.cc draw.cc studio_map.cc
                  DEPS mocap_core opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(mocap_report SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mocap_add_test(report_test SRCS charts_test.cc draw_test.cc frame_overlay_test.cc studio_map_test.cc test_pictures.cc DEPS mocap_report)
target_include_directories(report_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
