# The viewer: `mocap view DIR` and `mocap live --web` serve a three.js page (view/web/) over
# HTTP and a WebSocket (civetweb, Debian's libcivetweb-dev; see docs/viewer.md for the choice).
# Debian's civetweb-config.cmake also imports the civetweb server program (another package),
# so the library is found directly.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY NAMES civetweb REQUIRED)
add_library(mocap_civetweb INTERFACE)
target_include_directories(mocap_civetweb INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(mocap_civetweb INTERFACE ${CIVETWEB_LIBRARY})
mocap_add_library(view SRCS capture_folder.cc web_server.cc live_feed.cc
  DEPS mocap_io mocap_figure_io mocap_ik mocap_camera mocap_core nlohmann_json::nlohmann_json)
target_link_libraries(mocap_view PRIVATE mocap_civetweb)

# The page beside the programs (build/bin/web): its own files and three.js from npm
# (tools/web, installed by scripts/install-deps.sh). Without three.js the page is still copied
# and `mocap view` says what is missing.
set(page_out ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/web)
set(page_files index.html viewer.js viewer.css)
set(three_dir ${PROJECT_SOURCE_DIR}/tools/web/node_modules/three)
set(page_outputs)
foreach(f ${page_files})
  add_custom_command(OUTPUT ${page_out}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/web/${f} ${page_out}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
  list(APPEND page_outputs ${page_out}/${f})
endforeach()
if(EXISTS ${three_dir}/build/three.module.js)
  foreach(pair "build/three.module.js:three.module.js" "examples/jsm/controls/OrbitControls.js:addons/controls/OrbitControls.js"
               "LICENSE:LICENSE")
    string(REPLACE ":" ";" pair ${pair})
    list(GET pair 0 from)
    list(GET pair 1 to)
    add_custom_command(OUTPUT ${page_out}/three/${to}
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${three_dir}/${from} ${page_out}/three/${to}
      DEPENDS ${three_dir}/${from})
    list(APPEND page_outputs ${page_out}/three/${to})
  endforeach()
else()
  message(WARNING "three.js is not installed (tools/web/node_modules): `mocap view` will say so; run scripts/install-deps.sh")
endif()
add_custom_target(viewer_page ALL DEPENDS ${page_outputs})

mocap_add_test(view_test SRCS capture_folder_test.cc web_server_test.cc live_feed_test.cc DEPS mocap_view mocap_sim mocap_civetweb TIMEOUT 120)

# The page in a real browser (Debian's chromium, driven by playwright-core from tools/web), on one run
# of the default scenario and a live replay of its blobs.
add_test(NAME view_browser COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/browser_tests/viewer_test.mjs
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(view_browser PROPERTIES LABELS e2e TIMEOUT 300
  ENVIRONMENT "MOCAP_ROOT=${PROJECT_SOURCE_DIR};MOCAP_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
