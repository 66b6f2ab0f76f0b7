# wandrec_net: the upload protocol (docs/protocol.md), the crash-safe outbox,
# the uploader (client, own thread) and the reference receiver (server).
add_library(wandrec_net protocol.cpp outbox.cpp uploader.cpp file_store.cpp receiver.cpp)
target_link_libraries(wandrec_net PUBLIC wandrec_common PRIVATE wandrec_asio OpenSSL::Crypto
                                                                spdlog::spdlog)
