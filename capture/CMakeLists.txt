# What a camera computer runs: detection and frame recordings (no twin: neither MuJoCo nor GL).
mocap_add_library(capture SRCS background.cc blob_detector.cc frame_set_detector.cc frame_file.cc DEPS mocap_camera mocap_core nlohmann_json::nlohmann_json)
# The twin's frame sources: rendered (SimSource) and observed analytically.
mocap_add_library(sim_capture SRCS analytic_observer.cc sim_source.cc DEPS mocap_capture mocap_sim)
mocap_add_test(blob_detector_test SRCS blob_detector_test.cc background_test.cc frame_set_detector_test.cc DEPS mocap_capture)
mocap_add_test(capture_test SRCS frame_file_test.cc sim_source_test.cc DEPS mocap_sim_capture
               LABELS render TIMEOUT 900)
# Acceptance tests on rendered frames: the render against the truth (foundation issue) and the
# detector against the truth (detection issue).
mocap_add_test(render_truth_test SRCS render_truth_test.cc DEPS mocap_sim_capture
               LABELS render TIMEOUT 900)
mocap_add_test(detection_accuracy_test SRCS detection_accuracy_test.cc DEPS mocap_sim_capture
               LABELS render TIMEOUT 900)
# The analytic observation path against the rendered one on the same frames of a scenario (one
# filmed session shared by its tests; mocap_scenarios only loads the scenario).
mocap_add_test(analytic_observer_test SRCS analytic_observer_test.cc DEPS mocap_sim_capture mocap_scenarios
               LABELS render TIMEOUT 900 ONE_PROCESS)

# Real GenICam cameras (Aravis) and Aravis's fake GigE Vision cameras serving the twin's frames.
mocap_add_library(aravis SRCS aravis_source.cc fake_gv_cameras.cc live_rig.cc DEPS mocap_capture PkgConfig::ARAVIS nlohmann_json::nlohmann_json)
mocap_add_test(live_rig_test SRCS live_rig_test.cc aravis_source_test.cc fake_gv_cameras_test.cc DEPS mocap_aravis)
