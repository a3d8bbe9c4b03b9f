# motex_proto: the wire format (header-only), shared by server, client and tests.
add_library(motex_proto INTERFACE)
target_include_directories(motex_proto INTERFACE ${PROJECT_SOURCE_DIR})
# The frame codecs it decodes with (Draco, the delta grid) are the format layer's.
target_link_libraries(motex_proto INTERFACE motex_format)
