mocap_add_library(io SRCS calibration_file.cc detections_file.cc
  marker_recording.cc marker_recording_text.cc markers_csv.cc c3d.cc c3d_reader.cc marker_file.cc trc.cc blob_file.cc
  rigid_body_file.cc rigid_bodies_csv.cc subjects_file.cc
  DEPS mocap_camera mocap_reconstruction mocap_core)
mocap_add_test(io_test SRCS blob_file_test.cc calibration_file_test.cc detections_file_test.cc rigid_body_file_test.cc
               rigid_bodies_csv_test.cc subjects_file_test.cc
               DEPS mocap_io)
# Marker files (markers.csv, C3D, TRC); runs io/c3d_spec_check.py (python3) on a written C3D.
# The marker files (test_recordings: their shared recordings and bytes).
mocap_add_test(io_marker_files_test SRCS c3d_test.cc c3d_reader_test.cc trc_test.cc markers_csv_test.cc marker_recording_test.cc marker_recording_text_test.cc marker_file_test.cc
               test_recordings.cc DEPS mocap_io)
# C3D files other systems wrote (io/testdata/c3d-samples, with an independent reader's values).
mocap_add_test(io_c3d_samples_test SRCS c3d_samples_test.cc DEPS mocap_io)
