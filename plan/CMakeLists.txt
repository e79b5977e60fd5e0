# The studio planner (`mocap plan`): rooms, the layout's prediction, the search, its files.
mocap_add_library(plan SRCS room.cc prediction.cc planner.cc plan_files.cc
                  DEPS mocap_scenarios mocap_report nlohmann_json::nlohmann_json)
mocap_add_test(plan_test SRCS room_test.cc prediction_test.cc planner_test.cc plan_files_test.cc DEPS mocap_plan)
# The library rooms planned (a few seconds each; a minute under the sanitizers, so not there).
mocap_add_test(planner_acceptance_test SRCS planner_acceptance_test.cc DEPS mocap_plan LABELS plan ONE_PROCESS)
# The plan filmed by the twin: the plan's and the ring's scenarios, two motions, end to end.
mocap_add_test(plan_twin_test SRCS plan_twin_test.cc DEPS mocap_plan LABELS render TIMEOUT 900 ONE_PROCESS)
