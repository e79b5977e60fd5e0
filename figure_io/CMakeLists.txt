# Figure files (BVH, glTF binary): see README.md and the headers.
# tinygltf: Debian builds it as a shared library (libtinygltf-dev), with its image and JSON
# dependencies inside; GLOBAL so that targets linking mocap_figure_io elsewhere resolve it.
find_package(TinyGLTF REQUIRED GLOBAL)
mocap_add_library(figure_io SRCS figure_frames.cc bvh_writer.cc gltf_writer.cc joints_csv.cc DEPS mocap_ik)
target_link_libraries(mocap_figure_io PRIVATE TinyGLTF::TinyGLTF)

# Reads the files back (own BVH parser, sim's reader, tinygltf) and runs the Khronos validator
# (node; `npm ci --prefix tools/gltf-validator` installs it).
mocap_add_test(figure_io_test SRCS bvh_writer_test.cc figure_frames_test.cc gltf_writer_test.cc joints_csv_test.cc test_figures.cc DEPS mocap_figure_io mocap_sim TinyGLTF::TinyGLTF)

# The Blender check's sample files (figure.bvh, figure.glb, expected.json).
add_executable(figure_sample_files write_sample_files.cc)
mocap_target_defaults(figure_sample_files)
target_link_libraries(figure_sample_files PRIVATE mocap_figure_io nlohmann_json::nlohmann_json)

# Opt-in (label blender): Blender 3.4 imports both files and compares them with expected.json.
# Skipped (exit 77) unless MOCAP_BLENDER=1; scripts/test-blender.sh sets it.
add_test(NAME blender_import
  COMMAND ${PROJECT_SOURCE_DIR}/tests/blender/run_import_check.sh $<TARGET_FILE:figure_sample_files>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(blender_import PROPERTIES LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 600
  ENVIRONMENT "MOCAP_ROOT=${PROJECT_SOURCE_DIR}")
