add_executable(stereocast-preview main.cpp)
target_link_libraries(stereocast-preview PRIVATE sc_present CLI11::CLI11)
target_include_directories(stereocast-preview PRIVATE ${PROJECT_SOURCE_DIR}/apps)
