# The replay viewer (README.md here): the page assembled into ${CMAKE_BINARY_DIR}/share/spinner/viewer
# and spinner-view (Python 3, standard library) copied to ${CMAKE_BINARY_DIR}/bin, the same layout
# as the install, so spinner-view finds the page beside it in both.
#
#   share/spinner/viewer/index.html, viewer.css, js/*.js      the page (tools/viewer/page)
#   share/spinner/viewer/vendor/three.module.js, three.core.js, OrbitControls.js
#                                                             three.js, pinned by package.json and
#                                                             package-lock.json, installed with
#                                                             `npm ci` into the build tree (the
#                                                             source tree is never written)
#
# Nothing is fetched when the page is viewed.
find_program(SPINNER_NPM_EXECUTABLE npm)
if(NOT SPINNER_NPM_EXECUTABLE)
  message(WARNING "npm not found: the viewer page cannot be assembled (scripts/run installs it)")
  set(SPINNER_NPM_EXECUTABLE npm)
endif()

set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(page_dir ${CMAKE_BINARY_DIR}/share/spinner/viewer)
set(three ${npm_dir}/node_modules/three)
add_custom_command(OUTPUT ${three}/build/three.module.js ${three}/build/three.core.js
                          ${three}/examples/jsm/controls/OrbitControls.js
  COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}
  COMMAND ${SPINNER_NPM_EXECUTABLE} ci --no-audit --no-fund --prefix ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E touch ${three}/build/three.module.js ${three}/build/three.core.js
          ${three}/examples/jsm/controls/OrbitControls.js
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci: three.js for the viewer page"
  VERBATIM)

file(GLOB page_js CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page/js/*.js)
set(page_outputs)
foreach(src ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.css ${page_js})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR}/page ${src})
  add_custom_command(OUTPUT ${page_dir}/${rel}
    COMMAND ${CMAKE_COMMAND} -E copy ${src} ${page_dir}/${rel}
    DEPENDS ${src} VERBATIM)
  list(APPEND page_outputs ${page_dir}/${rel})
endforeach()
foreach(src ${three}/build/three.module.js ${three}/build/three.core.js
            ${three}/examples/jsm/controls/OrbitControls.js)
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${page_dir}/vendor/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${src} ${page_dir}/vendor/${name}
    DEPENDS ${src} VERBATIM)
  list(APPEND page_outputs ${page_dir}/vendor/${name})
endforeach()
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/bin/spinner-view
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/spinner_view.py ${CMAKE_BINARY_DIR}/bin/spinner-view
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/spinner_view.py VERBATIM)
add_custom_target(spinner_viewer_page ALL DEPENDS ${page_outputs} ${CMAKE_BINARY_DIR}/bin/spinner-view)

install(DIRECTORY ${page_dir}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/spinner/viewer)
install(PROGRAMS ${CMAKE_CURRENT_SOURCE_DIR}/spinner_view.py DESTINATION ${CMAKE_INSTALL_BINDIR}
        RENAME spinner-view)
