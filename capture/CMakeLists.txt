mocap_add_library(capture SRCS blob_detector.cc frame_file.cc sim_source.cc DEPS mocap_sim)
mocap_add_test(capture_test SRCS frame_file_test.cc sim_source_test.cc DEPS mocap_capture
               LABELS render TIMEOUT 900)
# The render-vs-truth acceptance test of the foundation issue.
mocap_add_test(render_truth_test SRCS render_truth_test.cc DEPS mocap_capture
               LABELS render TIMEOUT 900)
