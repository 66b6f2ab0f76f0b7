# wandrec_net: the upload protocol (docs/protocol.md), the crash-safe outbox,
# the uploader (client, own thread) and the reference receiver (server, on a
# caller's asio::io_context, hence Asio is a public dependency).
add_library(wandrec_net protocol.cpp outbox.cpp uploader.cpp file_store.cpp receiver.cpp)
target_link_libraries(wandrec_net PUBLIC wandrec_common wandrec_asio spdlog::spdlog
                                  PRIVATE OpenSSL::Crypto)
