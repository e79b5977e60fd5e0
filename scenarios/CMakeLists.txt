mocap_add_library(scenarios SRCS scenario.cc scenario_keys.cc stressors.cc reconstruction_score.cc centroid_score.cc joint_score.cc pipeline.cc run_metrics.cc calibration_session.cc sweep.cc rigid_body_score.cc
                  DEPS mocap_sim_capture mocap_reconstruction mocap_calibration mocap_io mocap_ik mocap_live mocap_core
                       nlohmann_json::nlohmann_json)
mocap_add_test(scenario_test SRCS scenario_test.cc scenario_keys_test.cc stressors_test.cc run_metrics_test.cc centroid_score_test.cc joint_score_test.cc
               reconstruction_score_test.cc rigid_body_score_test.cc calibration_session_test.cc DEPS mocap_scenarios)
# Acceptance: reconstruction and labeling on the twin's scenarios, scored against the truth.
mocap_add_test(reconstruction_accuracy_test SRCS reconstruction_accuracy_test.cc DEPS mocap_scenarios
               LABELS render TIMEOUT 1500 ONE_PROCESS)
# The scenario library against the thresholds each file states; the pipeline on a short run.
mocap_add_test(library_test SRCS library_test.cc pipeline_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 1500)
# The long session (20000+ frames, flat memory): one process, started first.
mocap_add_test(long_session_test SRCS long_session_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 1500 ONE_PROCESS)
# Centroids and ghosts across sensors (read noise and black level), rendered.
mocap_add_test(sensor_noise_test SRCS sensor_noise_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 900)
# Studios other than the paper's ring: calibrated and tracked.
mocap_add_test(studio_test SRCS studio_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 1200)
# The robustness sweep: draws, and a small sweep end to end.
mocap_add_test(sweep_test SRCS sweep_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 900)
# The live rig's subject measurement (retried through the capture), on computed detections.
mocap_add_test(live_subject_test SRCS live_subject_test.cc DEPS mocap_scenarios LABELS render TIMEOUT 600)
