add_executable(stereocast-profile main.cpp)
target_link_libraries(stereocast-profile PRIVATE sc_render CLI11::CLI11)
