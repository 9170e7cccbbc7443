# The `tessera` command-line client (Python 3, standard library only):
# BUILD/bin/tessera beside the server and worker, its package in
# BUILD/lib/tessera-cli/tessera_cli.
file(GLOB CLI_MODULES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tessera_cli/*.py)
set(CLI_PACKAGE_DIR ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/tessera-cli/tessera_cli)
add_custom_target(tessera-cli ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CLI_PACKAGE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CLI_MODULES} ${CLI_PACKAGE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/tessera ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/tessera
  DEPENDS ${CLI_MODULES} ${CMAKE_CURRENT_SOURCE_DIR}/tessera
  COMMENT "Installing the tessera CLI into ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
