# Fuzz targets for the inputs strangers send: specs, genomes and packed genomes (docs/reliability.md).
# With ERO_FUZZ=ON and clang (scripts/fuzz.sh) they are libFuzzer binaries; otherwise each is
# linked with fuzz_driver.cpp, which runs the corpus and deterministic mutations in ctest.
set(ERO_FUZZ_TARGETS spec_fuzz genome_fuzz packed_fuzz)
set(spec_fuzz_libs ero_project ero_proto)
set(spec_fuzz_corpus ${PROJECT_SOURCE_DIR}/examples/thesis)
set(genome_fuzz_libs ero_phenotype ero_genome ero_proto)
set(genome_fuzz_corpus ${PROJECT_SOURCE_DIR}/examples/creatures)
# (Its inputs are edit scripts on the packed examples: any bytes will do as a corpus.)
set(packed_fuzz_libs ero_genome ero_proto)
set(packed_fuzz_corpus ${PROJECT_SOURCE_DIR}/examples/creatures)
foreach(target IN LISTS ERO_FUZZ_TARGETS)
  if(ERO_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${target}.cpp fuzz_driver.cpp)
    add_test(NAME FuzzSmoke.${target}
             COMMAND ${target} --iterations 20000 ${${target}_corpus}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(FuzzSmoke.${target} PROPERTIES TIMEOUT 300)
  endif()
  target_link_libraries(${target} PRIVATE ${${target}_libs} ero_warnings)
endforeach()
target_compile_definitions(packed_fuzz PRIVATE
  ERO_CREATURES_DIR="${PROJECT_SOURCE_DIR}/examples/creatures")
