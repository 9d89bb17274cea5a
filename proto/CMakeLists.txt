# The wire codec: the only C++ code that includes msgpack.
find_package(msgpack CONFIG REQUIRED)
add_library(tcrl_proto value.cpp value_json.cpp codec.cpp fields.cpp utf8.cpp)
target_include_directories(tcrl_proto PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcrl_proto PUBLIC nlohmann_json::nlohmann_json PRIVATE msgpackc-cxx)

# CurveZMQ certificates, shared by the server, the clients and tcrl-keygen.
add_library(tcrl_curve curve_certificate.cpp key_file.cpp)
target_include_directories(tcrl_curve PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcrl_curve PUBLIC cppzmq)
add_executable(tcrl-keygen tcrl_keygen.cpp)
target_link_libraries(tcrl-keygen PRIVATE tcrl_curve CLI11::CLI11)
