# libFuzzer targets (clang only; scripts/fuzz.sh builds and runs them).
add_executable(fuzz_request fuzz_request.cpp)
target_link_libraries(fuzz_request PRIVATE tcrl_service)
target_link_options(fuzz_request PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_checkpoint fuzz_checkpoint.cpp)
target_link_libraries(fuzz_checkpoint PRIVATE tcrl_service ZLIB::ZLIB)
target_link_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_fmu_files fuzz_fmu_files.cpp)
target_link_libraries(fuzz_fmu_files PRIVATE tcrl_fmu)
target_link_options(fuzz_fmu_files PRIVATE -fsanitize=fuzzer)
