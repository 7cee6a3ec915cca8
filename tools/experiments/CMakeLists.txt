# tools/experiments: muitare-experiments, a Python script that runs from the source tree. A link to it
# in the build's bin folder sits beside muitare-sim, which it then uses by default.
file(MAKE_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/muitare-experiments ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/muitare-experiments
     SYMBOLIC)
