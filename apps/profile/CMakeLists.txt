add_executable(stereocast-profile main.cpp)
target_link_libraries(stereocast-profile PRIVATE sc_render CLI11::CLI11)
target_include_directories(stereocast-profile PRIVATE ${PROJECT_SOURCE_DIR}/apps)
