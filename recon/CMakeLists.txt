mocap_add_library(camera SRCS camera_models.cc rig.cc triangulation.cc DEPS mocap_core)
mocap_add_library(reconstruction SRCS correspondence.cc assignment.cc tpose_labeler.cc marker_tracker.cc tracker_options.cc tracker_tuning.cc tracker_views.cc tracker_loose_pairs.cc
                  tracker_reacquisition.cc tracker_gap_filling.cc tracker_swaps.cc any_pose_labeler.cc any_pose_search.cc place_fit.cc
                  camera_watch.cc image_light.cc rigid_body.cc rigid_body_tracker.cc subjects_tracker.cc
                  DEPS mocap_camera)
mocap_add_test(camera_models_test SRCS camera_models_test.cc rig_test.cc DEPS mocap_camera)

mocap_add_library(calibration SRCS calibration_tools.cc calibration_residuals.cc lframe_fit.cc calibration.cc calibration_report.cc
                  DEPS mocap_camera Ceres::ceres opencv_core opencv_calib3d nlohmann_json::nlohmann_json)
target_include_directories(mocap_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mocap_add_test(calibration_test SRCS calibration_test.cc calibration_report_test.cc calibration_residuals_test.cc calibration_tools_test.cc lframe_fit_test.cc DEPS mocap_calibration mocap_sim)
# Acceptance: a wand session filmed by the twin, detected and calibrated.
mocap_add_test(calibration_accuracy_test SRCS calibration_accuracy_test.cc
               DEPS mocap_calibration mocap_scenarios mocap_sim_capture LABELS render TIMEOUT 1200 ONE_PROCESS)
# The reconstruction units on synthetic frames of the ring rig (test_scene: their shared scene).
mocap_add_test(reconstruction_test SRCS assignment_test.cc correspondence_test.cc tpose_labeler_test.cc
               marker_tracker_test.cc tracker_options_test.cc tracker_tuning_test.cc tracker_views_test.cc tracker_gap_filling_test.cc tracker_reacquisition_test.cc
               tracker_loose_pairs_test.cc tracker_swaps_test.cc subjects_tracker_test.cc triangulation_test.cc test_scene.cc
               DEPS mocap_reconstruction mocap_sim)
mocap_add_test(any_pose_labeler_test SRCS any_pose_labeler_test.cc any_pose_search_test.cc DEPS mocap_reconstruction mocap_sim)
# The geometry the tracker places markers and bodies with, on random draws.
mocap_add_test(reconstruction_geometry_test SRCS place_fit_test.cc rigid_body_test.cc rigid_body_tracker_test.cc
               DEPS mocap_reconstruction)
mocap_add_test(image_light_test SRCS image_light_test.cc DEPS mocap_reconstruction)
mocap_add_test(camera_watch_test SRCS camera_watch_test.cc DEPS mocap_reconstruction mocap_sim)
