# wandrec_emit: turns a keyframe result into files an MR server runs or loads.
# Depends on wandrec_pipeline only (plus nlohmann-json); no hardware.
# Until the emitters land this is an interface target.
add_library(wandrec_emit INTERFACE)
target_link_libraries(wandrec_emit INTERFACE wandrec_pipeline)
