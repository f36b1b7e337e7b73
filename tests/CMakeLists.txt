find_package(GTest REQUIRED)
include(GoogleTest)

add_library(sc_test_support STATIC support.cpp scene.cpp)
target_link_libraries(sc_test_support PUBLIC sc_render GTest::gtest)
target_compile_definitions(sc_test_support PUBLIC STEREOCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           STEREOCAST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

function(stereocast_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE sc_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "LP_NUM_THREADS=2")
endfunction()

stereocast_test(test_oracle test_oracle.cpp)
stereocast_test(test_stereo test_stereo.cpp)
stereocast_test(test_volume test_volume.cpp)
stereocast_test(test_dssim test_dssim.cpp)
stereocast_test(test_layers test_layers.cpp)
stereocast_test(test_fused test_fused.cpp)
stereocast_test(test_fused_loops test_fused_loops.cpp)
stereocast_test(test_hybrid test_hybrid.cpp)
stereocast_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli stereocast-render)
stereocast_test(test_profile test_profile.cpp)
add_dependencies(test_profile stereocast-profile)
add_executable(test_preview test_preview.cpp)
target_link_libraries(test_preview PRIVATE sc_test_support GTest::gtest_main)
# One X server at a time: xvfb-run -a can race for a display number.
gtest_discover_tests(test_preview DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK xvfb ENVIRONMENT "LP_NUM_THREADS=2")
add_dependencies(test_preview stereocast-preview)
add_executable(test_hud test_hud.cpp)
target_link_libraries(test_hud PRIVATE sc_test_support sc_present GTest::gtest_main nlohmann_json::nlohmann_json)
gtest_discover_tests(test_hud DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK xvfb ENVIRONMENT "LP_NUM_THREADS=2")
add_dependencies(test_hud stereocast-preview)
stereocast_test(test_formats test_formats.cpp)
add_dependencies(test_formats stereocast-render)
stereocast_test(test_geometry test_geometry.cpp)
stereocast_test(test_first_look test_first_look.cpp)
target_link_libraries(test_first_look PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_first_look stereocast-render)
stereocast_test(test_pipelines test_pipelines.cpp)
stereocast_test(test_clipping test_clipping.cpp)
stereocast_test(test_mesh test_mesh.cpp)
add_dependencies(test_mesh stereocast-render)
stereocast_test(test_surfaces test_surfaces.cpp)
target_link_libraries(test_mesh PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_clipping stereocast-render)

# Subgroups of 4 and 16 lanes (lavapipe's LP_NATIVE_VECTOR_WIDTH=128 and 512; 256 gives the 8 of the
# runs above): the GPU tests again, whole binaries, one test each. 4 lanes is llvmpipe's width on
# CPUs without AVX, so those runs take no AVX2 or AVX-512 code (GALLIUM_OVERRIDE_CPU_CAPS=avx):
# 128-bit vectors with AVX-512 code, a mix no CPU runs by default, corrupt LLVM 15's heap in the
# rasterizer on an AVX-512 Zen 5 (6 of 6 runs of the surface tests; 0 of 6 with AVX or SSE4.1 code,
# notes §18). Each width compiles its own code: gpu::Context gives llvmpipe's disk cache a folder per
# LP_NATIVE_VECTOR_WIDTH, whose key ignores it (notes §26). At 512 bits LLVM 15 crashes compiling any
# draw: the surface tests skip there (Context::requireDrawing).
set(lanes4 "LP_NATIVE_VECTOR_WIDTH=128;GALLIUM_OVERRIDE_CPU_CAPS=avx;LP_NUM_THREADS=2")
set(lanes16 "LP_NATIVE_VECTOR_WIDTH=512;LP_NUM_THREADS=2")
foreach(width 128 512)
  if(width EQUAL 128)
    set(env "${lanes4}")
  else()
    set(env "${lanes16}")
  endif()
  foreach(binary test_layers test_fused test_fused_loops test_hybrid test_oracle test_pipelines test_clipping test_surfaces)
    add_test(NAME subgroups${width}.${binary} COMMAND ${binary})
    set_tests_properties(subgroups${width}.${binary} PROPERTIES ENVIRONMENT "${env}")
  endforeach()
endforeach()
# The panel's draws at 4-lane vectors, lavapipe's width on CPUs without AVX (ImGui's own Vulkan
# backend crashed llvmpipe there, notes §17). At 512 bits LLVM 15 crashed in the preview's blit,
# with or without the panel; the preview now refuses it (exit 2, notes §26): not tested.
# A CPU without F16C: fused mode's packed slots crashed LLVM 15 there (SIGILL while compiling
# packHalf2x16, notes §18).
add_test(NAME sse41.FusedPackedSlots COMMAND test_fused --gtest_filter=FusedTest.SharedMemoryLimitPicksTheSlotFormat)
set_tests_properties(sse41.FusedPackedSlots PROPERTIES ENVIRONMENT "GALLIUM_OVERRIDE_CPU_CAPS=sse4.1;LP_NUM_THREADS=2")
add_test(NAME subgroups128.test_hud COMMAND test_hud)
set_tests_properties(subgroups128.test_hud PROPERTIES RESOURCE_LOCK xvfb ENVIRONMENT "${lanes4}")
