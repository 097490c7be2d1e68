# Protocol and fault tests: pytest files that drive the real `shadepipe serve` through pipes
# and sockets (tests/protocol/wire.py), and the Python client's tests (api/python/tests).
# They need Debian's python3-pytest and python3-jsonschema (replies are validated against
# api/schema/reply.schema.json).
set(shadepipe_pytest /usr/bin/python3 -m pytest -q -p no:cacheprovider)

function(shadepipe_pytest name label)
  add_test(NAME ${name} COMMAND ${shadepipe_pytest} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    LABELS ${label}
    TIMEOUT 600
    ENVIRONMENT "SHADEPIPE_BIN=$<TARGET_FILE:shadepipe>")
endfunction()

shadepipe_pytest(protocol_transcripts protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_transcripts.py)
shadepipe_pytest(protocol_sockets protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_sockets.py)
shadepipe_pytest(protocol_gltf protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_gltf.py)
shadepipe_pytest(protocol_textures protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_textures.py)
shadepipe_pytest(protocol_shader_cache protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_shader_cache.py)
shadepipe_pytest(protocol_shader_presets protocol
  ${CMAKE_CURRENT_SOURCE_DIR}/test_shader_presets.py)
shadepipe_pytest(protocol_inline_lighting protocol
  ${CMAKE_CURRENT_SOURCE_DIR}/test_inline_lighting.py)
shadepipe_pytest(protocol_cull_hidden protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_cull_hidden.py)
shadepipe_pytest(protocol_accuracy protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_accuracy.py)
shadepipe_pytest(protocol_sandbox protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_sandbox.py)
shadepipe_pytest(protocol_render_threads protocol
  ${CMAKE_CURRENT_SOURCE_DIR}/test_render_threads.py)
shadepipe_pytest(protocol_access_control protocol
  ${CMAKE_CURRENT_SOURCE_DIR}/test_access_control.py)
shadepipe_pytest(protocol_output_formats protocol
  ${CMAKE_CURRENT_SOURCE_DIR}/test_output_formats.py)
shadepipe_pytest(protocol_pipelining protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_pipelining.py)
# systemd-socket-activate and systemd-analyze (Debian's systemd); its tests skip without.
shadepipe_pytest(protocol_systemd protocol ${CMAKE_CURRENT_SOURCE_DIR}/test_systemd.py)
shadepipe_pytest(protocol_python_client protocol ${PROJECT_SOURCE_DIR}/api/python/tests)
shadepipe_pytest(fault_workers_and_clients fault ${CMAKE_CURRENT_SOURCE_DIR}/test_faults.py)
