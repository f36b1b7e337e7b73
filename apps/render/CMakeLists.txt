add_executable(stereocast-render main.cpp)
target_link_libraries(stereocast-render PRIVATE sc_render CLI11::CLI11)
target_include_directories(stereocast-render PRIVATE ${PROJECT_SOURCE_DIR}/apps)
