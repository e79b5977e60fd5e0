mocap_add_library(live SRCS live_pipeline.cc DEPS mocap_reconstruction mocap_ik mocap_io mocap_core)
# A camera rank of an MPI session (mocap-camera, and mocap live --mpi's camera ranks).
mocap_add_library(camera_node SRCS camera_node.cc DEPS mocap_capture mocap_aravis mocap_io MPI::MPI_C)
mocap_add_test(live_pipeline_test SRCS live_pipeline_test.cc DEPS mocap_live mocap_sim)
