# SPDX-License-Identifier: MIT
# Fuzz targets (docs/testing.md, "Fuzzing"): one LLVMFuzzerTestOneInput per
# parser of untrusted bytes, each with a seed corpus in corpus/<target>/.
#  - With WANDREC_FUZZ (the `fuzz` preset: clang-14, everything built with
#    -fsanitize=fuzzer-no-link,address,undefined) each is a libFuzzer binary
#    fuzz_<target>; `scripts/fuzz` runs them, the target fuzz_targets builds all.
#  - In every other build each is linked with replay_main.cpp instead and a
#    unit test feeds it every file of its corpus, so the seeds and the inputs
#    kept from findings (corpus/<target>/regress-*) are regression tests of
#    the normal suite.
set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(WANDREC_FUZZ)
  add_custom_target(fuzz_targets)
endif()

function(wandrec_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  if(WANDREC_FUZZ)
    add_executable(fuzz_${name} ${F_SOURCES})
    target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_targets fuzz_${name})
  else()
    add_executable(fuzz_replay_${name} ${F_SOURCES} replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${F_LIBS})
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_replay_${name} ${_corpus}/${name})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS unit TIMEOUT 60)
  endif()
endfunction()

wandrec_fuzz_target(protocol SOURCES protocol.cpp ${PROJECT_SOURCE_DIR}/daemon/net/protocol.cpp
                    LIBS wandrec_common OpenSSL::Crypto)
wandrec_fuzz_target(mrs SOURCES mrs.cpp LIBS wandrec_emit)
wandrec_fuzz_target(motion SOURCES motion.cpp LIBS wandrec_emit)
wandrec_fuzz_target(csv SOURCES csv.cpp LIBS wandrec_pipeline_io)
# The sources the config reader needs are compiled in rather than
# wandrec_daemon, wandrec_net and wandrec_tracker linked: clang-14 cannot
# build the coroutines of wandrec_net against Debian 12's libstdc++, and
# the tracker's OpenCV code would only lengthen the build.
wandrec_fuzz_target(config SOURCES config.cpp ${PROJECT_SOURCE_DIR}/daemon/config.cpp
                                   ${PROJECT_SOURCE_DIR}/daemon/net/tls.cpp
                                   ${PROJECT_SOURCE_DIR}/daemon/net/protocol.cpp
                                   ${PROJECT_SOURCE_DIR}/tracker/detector_settings.cpp
                    LIBS wandrec_backends wandrec_pipeline_io wandrec_emit wandrec_asio
                         OpenSSL::SSL OpenSSL::Crypto)
wandrec_fuzz_target(wand_link SOURCES wand_link.cpp LIBS wandrec_serial)
wandrec_fuzz_target(control SOURCES control.cpp ${PROJECT_SOURCE_DIR}/daemon/control_server.cpp
                    LIBS wandrec_asio spdlog::spdlog nlohmann_json::nlohmann_json)
wandrec_fuzz_target(frame_image SOURCES frame_image.cpp LIBS wandrec_replay)
