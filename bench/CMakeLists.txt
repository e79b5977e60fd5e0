add_executable(render_bench render_bench.cc)
mocap_target_defaults(render_bench)
target_link_libraries(render_bench PRIVATE mocap_sim_capture benchmark::benchmark)

# Detection beside OpenCV's ready-made options (OpenCV is only a comparison here).
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d)
add_executable(detector_bench detector_bench.cc)
mocap_target_defaults(detector_bench)
target_link_libraries(detector_bench PRIVATE mocap_sim_capture benchmark::benchmark opencv_core opencv_imgproc opencv_features2d)
target_include_directories(detector_bench PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(reconstruction_bench reconstruction_bench.cc)
mocap_target_defaults(reconstruction_bench)
target_link_libraries(reconstruction_bench PRIVATE mocap_scenarios benchmark::benchmark)

add_executable(ik_bench ik_bench.cc)
mocap_target_defaults(ik_bench)
target_link_libraries(ik_bench PRIVATE mocap_ik mocap_sim benchmark::benchmark)

# Marker files (C3D read and write) and `mocap solve`'s work per frame.
add_executable(marker_files_bench marker_files_bench.cc)
mocap_target_defaults(marker_files_bench)
target_link_libraries(marker_files_bench PRIVATE mocap_solve mocap_io benchmark::benchmark)

# The viewer's live feed: a frame's message, and civetweb pushing it to a WebSocket client.
add_executable(view_bench view_bench.cc)
mocap_target_defaults(view_bench)
target_link_libraries(view_bench PRIVATE mocap_view mocap_sim mocap_civetweb benchmark::benchmark)

# `mocap plan`: planning time for 8 and 16 cameras, one move of the search.
add_executable(plan_bench plan_bench.cc)
mocap_target_defaults(plan_bench)
target_link_libraries(plan_bench PRIVATE mocap_plan benchmark::benchmark)
