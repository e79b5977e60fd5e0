mocap_add_library(live SRCS live_pipeline.cc DEPS mocap_reconstruction mocap_ik mocap_io mocap_core)
# A camera rank of an MPI session (mocap-camera, and mocap live --mpi's camera ranks).
mocap_add_library(camera_node SRCS camera_node.cc DEPS mocap_capture mocap_aravis mocap_io MPI::MPI_C)
mocap_add_test(live_pipeline_test SRCS live_pipeline_test.cc DEPS mocap_live mocap_sim)
# One camera rank in a real MPI world: a singleton world per run, in a child process of its own
# (the e2e camera_node_test in tests/ checks the mocap-camera binary).
mocap_add_test(live_camera_node_test SRCS camera_node_test.cc DEPS mocap_camera_node)
# The live server's other ranks' parts: its frame-set sources (detected here, a blob replay, the
# camera ranks over MPI) and the figure controller rank.
mocap_add_library(live_server SRCS blob_sets.cc controller_node.cc
                  DEPS mocap_camera_node mocap_capture mocap_aravis mocap_io mocap_ik MPI::MPI_C nlohmann_json::nlohmann_json)
mocap_add_test(live_server_test SRCS blob_sets_test.cc controller_node_test.cc DEPS mocap_live_server)
