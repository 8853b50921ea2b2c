# A spec's text (protobuf text format or JSON), the command line's overrides of it, the names of
# its enumerations (one vocabulary with the command line), and the table
# helpers that bind its fields to options structs. Checking values against the evolution's
# options is server/project's job.
add_library(ero_spec spec_text.cpp spec_overrides.cpp spec_names.cpp)
target_include_directories(ero_spec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_spec
  PUBLIC ero_proto ero_status
  PRIVATE ero_io ero_warnings fmt::fmt)
