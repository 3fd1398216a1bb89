# Fuzz targets (tests/fuzz/fuzz_*.cpp) and their corpora (tests/fuzz/corpus/<target>/): the seed
# inputs and every crash found so far. In every build each corpus is replayed once as a unit
# test (replay_main.cpp); with GRANFLOW_FUZZ (clang) the libFuzzer executables are built too,
# and scripts/fuzz.sh runs them.
set(fuzz_targets scene table lammps_dump h5md)
set(fuzz_libs_scene granflow_scene)
set(fuzz_libs_table granflow_theory)
set(fuzz_libs_lammps_dump granflow_coarsegrain)
set(fuzz_libs_h5md granflow_coarsegrain)
foreach(t IN LISTS fuzz_targets)
  add_executable(replay_${t} fuzz_${t}.cpp replay_main.cpp)
  target_link_libraries(replay_${t} PRIVATE ${fuzz_libs_${t}})
  add_test(NAME fuzz_corpus_${t} COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz_corpus_${t} PROPERTIES LABELS unit)
  if(GRANFLOW_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${fuzz_libs_${t}})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
