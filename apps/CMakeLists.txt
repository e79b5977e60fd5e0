add_executable(mocap mocap.cc body_command.cc export_command.cc solve_command.cc sweep_command.cc plan_command.cc live_command.cc live_commands.cc run_files.cc run_pictures.cc view_command.cc)
mocap_target_defaults(mocap)
target_link_libraries(mocap PRIVATE mocap_scenarios mocap_plan mocap_aravis mocap_camera_node mocap_live mocap_live_server mocap_view mocap_stream MPI::MPI_C mocap_io mocap_solve mocap_figure_io mocap_report mocap_calibration CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(mocap viewer_page)
# One camera computer of an MPI session: the detector, Aravis and the blob packets only.
add_executable(mocap-camera camera_node_main.cc)
mocap_target_defaults(mocap-camera)
target_link_libraries(mocap-camera PRIVATE mocap_camera_node MPI::MPI_C CLI11::CLI11)
