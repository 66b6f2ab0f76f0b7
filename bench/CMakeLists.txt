# SPDX-License-Identifier: MIT
# Google Benchmark programs: every bench/bench_<name>.cpp becomes an
# executable of that name. Built by default, never run by CI (timing does not
# belong in tests); docs/ quote their numbers next to the command that made them.
find_package(benchmark CONFIG QUIET)
if(NOT TARGET benchmark::benchmark)
  message(FATAL_ERROR "Google Benchmark not found: apt-get install libbenchmark-dev (or run scripts/bootstrap)")
endif()
file(GLOB _wandrec_benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
list(REMOVE_ITEM _wandrec_benches ${CMAKE_CURRENT_SOURCE_DIR}/bench_mqtt_broker.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/bench_realtime.cpp)
foreach(src ${_wandrec_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # bench_pipeline reruns the pipeline as the studio does, with its
  # allocator settings (common/heap_reuse.hpp), set in its own main().
  if(name STREQUAL "bench_pipeline")
    target_link_libraries(${name} PRIVATE benchmark::benchmark wandrec_common)
  else()
    target_link_libraries(${name} PRIVATE benchmark::benchmark_main)
  endif()
  target_link_libraries(${name} PRIVATE wandrec_pipeline wandrec_emit wandrec_tracker)
  target_compile_definitions(${name} PRIVATE WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# bench_mqtt_broker: one mosquitto on loopback (docs/deploy.md, How far one
# broker goes); its own main() raises the descriptor limit for its clients.
if(TARGET wandrec_mqtt)
  add_executable(bench_mqtt_broker bench_mqtt_broker.cpp)
  target_link_libraries(bench_mqtt_broker PRIVATE benchmark::benchmark wandrec_mqtt wandrec_asio PkgConfig::MOSQUITTO)
endif()
# bench_realtime: the daemon's capture chain (slot and tracker sink) fed
# a rendered take at camera rate (docs/tracking.md, Budget).
add_executable(bench_realtime bench_realtime.cpp)
target_link_libraries(bench_realtime PRIVATE benchmark::benchmark_main wandrec_daemon)
