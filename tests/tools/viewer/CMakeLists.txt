# tests/tools/viewer: the replay viewer (tools/viewer) in a real browser, Debian's Chromium
# (/usr/bin/chromium) driven by puppeteer-core, and its live mode against a ws server; both
# pinned by package.json and package-lock.json here and installed with `npm ci` into the build
# tree by a fixture test (the source tree is never written; PUPPETEER_SKIP_DOWNLOAD: no browser is
# downloaded). The replay is made by the viewer's own independent writer
# (tools/viewer/test/make_replay.js), until a study's replay can stand in: the tests take the
# study folder as an argument. With node, npm, chromium or the registry missing these tests
# FAIL: they are not optional.
find_program(SPINNER_NODE_EXECUTABLE node)
find_program(SPINNER_NPM_EXECUTABLE npm)
foreach(tool NODE NPM)
  if(NOT SPINNER_${tool}_EXECUTABLE)
    string(TOLOWER ${tool} name)
    message(WARNING "${name} not found: the viewer's browser tests will fail (scripts/run installs it)")
    set(SPINNER_${tool}_EXECUTABLE ${name})
  endif()
endforeach()

set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
configure_file(package.json ${npm_dir}/package.json COPYONLY)
configure_file(package-lock.json ${npm_dir}/package-lock.json COPYONLY)
add_test(NAME viewer_browser_install
  COMMAND ${SPINNER_NPM_EXECUTABLE} ci --no-audit --no-fund --prefix ${npm_dir})
set_tests_properties(viewer_browser_install PROPERTIES
  FIXTURES_SETUP viewer_node TIMEOUT 300 ENVIRONMENT "PUPPETEER_SKIP_DOWNLOAD=1")

set(study ${CMAKE_CURRENT_BINARY_DIR}/small_study)
add_test(NAME viewer_make_replay
  COMMAND ${SPINNER_NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/viewer/test/make_replay.js ${study} --seconds 6)
set_tests_properties(viewer_make_replay PROPERTIES FIXTURES_SETUP viewer_replay TIMEOUT 120)

# A real flight's replay too: a 6 s forest mission of spinner-navigate (every layer: poses,
# horizon, raw and de-skewed frames, LIO map, occupancy, plans), written by viewer/'s C++ writer.
set(navigate_study ${CMAKE_CURRENT_BINARY_DIR}/navigate_study)
add_test(NAME viewer_navigate_replay
  COMMAND ${CMAKE_BINARY_DIR}/bin/spinner-navigate --quiet --set scene.name=forest --set scene.seed=3
          --set mission.forest_goals_xy_m=[20,30] --set mission.max_time_s=6 --out ${navigate_study})
set_tests_properties(viewer_navigate_replay PROPERTIES FIXTURES_SETUP viewer_navigate TIMEOUT 300)

set(spinner_view ${CMAKE_BINARY_DIR}/bin/spinner-view)
add_test(NAME viewer_spinner_view_cli
  COMMAND ${SPINNER_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/spinner_view_cli_test.js
          --spinner-view ${spinner_view} --study ${study} --work ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(viewer_spinner_view_cli PROPERTIES FIXTURES_REQUIRED viewer_replay TIMEOUT 120)

set(browser_env "NODE_PATH=${npm_dir}/node_modules" "PUPPETEER_SKIP_DOWNLOAD=1")
add_test(NAME viewer_page
  COMMAND ${SPINNER_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_page_test.js
          --spinner-view ${spinner_view} --study ${study} --work ${CMAKE_CURRENT_BINARY_DIR}/page)
add_test(NAME viewer_live
  COMMAND ${SPINNER_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_live_test.js
          --spinner-view ${spinner_view} --study ${study})
# One Chromium at a time: each is several processes on a 2-core machine.
add_test(NAME viewer_page_navigate
  COMMAND ${SPINNER_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_page_test.js
          --spinner-view ${spinner_view} --study ${navigate_study} --work ${CMAKE_CURRENT_BINARY_DIR}/page_navigate)
set_tests_properties(viewer_page_navigate PROPERTIES
  FIXTURES_REQUIRED "viewer_node;viewer_navigate" ENVIRONMENT "${browser_env}" TIMEOUT 300
  RESOURCE_LOCK chromium)
set_tests_properties(viewer_page viewer_live PROPERTIES
  FIXTURES_REQUIRED "viewer_node;viewer_replay" ENVIRONMENT "${browser_env}" TIMEOUT 300
  RESOURCE_LOCK chromium)
