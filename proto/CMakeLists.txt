# motex_proto: the wire format (header-only), shared by server, client and tests.
add_library(motex_proto INTERFACE)
target_include_directories(motex_proto INTERFACE ${PROJECT_SOURCE_DIR})
