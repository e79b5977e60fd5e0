mocap_add_library(sim
  SRCS mujoco_util.cc humanoid_model.cc bvh.cc motion.cc twin.cc studio.cc gl_context.cc
       renderer.cc image_formation.cc calibration_motion.cc rigid_body_path.cc
  DEPS mocap_core mocap_camera mocap_mujoco Threads::Threads ${CMAKE_DL_LIBS})
mocap_add_test(bvh_test SRCS bvh_test.cc DEPS mocap_sim)
mocap_add_test(sim_test SRCS humanoid_model_test.cc motion_test.cc studio_test.cc calibration_motion_test.cc
                        soft_tissue_test.cc rigid_body_path_test.cc several_subjects_test.cc twin_test.cc image_formation_test.cc
                        mujoco_util_test.cc renderer_test.cc
               DEPS mocap_sim)
# Lets the per-pixel loops of image formation vectorize (sqrt need not set errno). The flag
# defines __NO_MATH_ERRNO__, which the shared precompiled header was built without: the file
# skips it (instead of a warning that it cannot use it).
set_source_files_properties(image_formation.cc PROPERTIES COMPILE_OPTIONS "-fno-math-errno" SKIP_PRECOMPILE_HEADERS ON)
# A GL context on this machine's headless GL (render: the sanitized unit tests leave Mesa out).
mocap_add_test(gl_context_test SRCS gl_context_test.cc DEPS mocap_sim LABELS render)
