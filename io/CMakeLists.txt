mocap_add_library(io SRCS calibration_file.cc detections_file.cc DEPS mocap_camera mocap_core)
mocap_add_test(io_test SRCS calibration_file_test.cc detections_file_test.cc DEPS mocap_io)
