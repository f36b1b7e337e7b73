# One target per module; dependencies point down only:
#   render -> stereo, volume, metrics, io, vk;  vk knows nothing of volumes or eyes.

add_library(sc_core INTERFACE)
target_include_directories(sc_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sc_core INTERFACE glm::glm)
add_library(stereocast::core ALIAS sc_core)

add_library(sc_vk STATIC
  vk/check.cpp
  vk/context.cpp
  vk/resources.cpp
  vk/pipeline.cpp
  vk/spirv_reflect.cpp
  vk/timer.cpp
  vk/swapchain.cpp
)
target_link_libraries(sc_vk PUBLIC sc_core sc_shaders Vulkan::Vulkan)
add_library(stereocast::vk ALIAS sc_vk)

add_library(sc_io STATIC
  io/image_io.cpp
  io/svg_plot.cpp
  io/output_batch.cpp
)
target_include_directories(sc_io PRIVATE ${STB_INCLUDE_DIR})
target_link_libraries(sc_io PUBLIC sc_core sc_config PRIVATE OpenEXR::OpenEXR nlohmann_json::nlohmann_json ZLIB::ZLIB)
add_library(stereocast::io ALIAS sc_io)

add_library(sc_volume STATIC
  volume/volume.cpp
  volume/procedural.cpp
  volume/raw.cpp
  volume/load.cpp
  volume/formats.cpp
  volume/formats_libs.cpp
  volume/isolated.cpp
  volume/modality.cpp
  volume/transfer_function.cpp
)
target_link_libraries(sc_volume PUBLIC sc_core sc_config
                      PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB ${TEEM_LIBRARY} ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY}
                      gdcmMSFF)
target_include_directories(sc_volume PRIVATE ${TEEM_INCLUDE_DIR} ${NIFTI_INCLUDE_DIR})
add_library(stereocast::volume ALIAS sc_volume)

find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED) # libtinygltf-dev: header only
add_library(sc_mesh STATIC
  mesh/mesh.cpp
)
target_include_directories(sc_mesh PRIVATE ${STB_INCLUDE_DIR} ${TINYGLTF_INCLUDE_DIR})
# tinygltf decodes images through stb_image, whose implementation sc_io holds.
target_link_libraries(sc_mesh PUBLIC sc_core PRIVATE sc_io nlohmann_json::nlohmann_json)
add_library(stereocast::mesh ALIAS sc_mesh)

add_library(sc_stereo STATIC
  stereo/rig.cpp
)
target_link_libraries(sc_stereo PUBLIC sc_core sc_config PRIVATE nlohmann_json::nlohmann_json)
add_library(stereocast::stereo ALIAS sc_stereo)

add_library(sc_metrics STATIC
  metrics/dssim.cpp
  metrics/holes.cpp
)
target_link_libraries(sc_metrics PUBLIC sc_core)
add_library(stereocast::metrics ALIAS sc_metrics)

add_library(sc_render STATIC
  render/frame_setup.cpp
  render/framing.cpp
  render/clipping.cpp
  render/shading.cpp
  render/cells.cpp
  render/cpu_oracle.cpp
  render/pipeline_cache.cpp
  render/volume_scene.cpp
  render/stereo_targets.cpp
  render/surfaces.cpp
  render/renderer.cpp
  render/scene_source.cpp
  render/job.cpp
  render/profiler_config.cpp
  render/profiler.cpp
  render/profile_report.cpp
)
find_package(Threads REQUIRED)
target_link_libraries(sc_render PUBLIC sc_vk sc_volume sc_mesh sc_stereo sc_metrics sc_io nlohmann_json::nlohmann_json
                      PRIVATE Threads::Threads)
add_library(stereocast::render ALIAS sc_render)
# Relative volume paths in benchmark configs also resolve against the source tree.
target_compile_definitions(sc_render PRIVATE STEREOCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_library(sc_present STATIC
  present/governor.cpp
  present/hud.cpp
  present/hud_panel.cpp
  present/preview.cpp
  present/preview_controls.cpp
)
target_link_libraries(sc_present PUBLIC sc_render PRIVATE glfw PkgConfig::IMGUI)
add_library(stereocast::present ALIAS sc_present)
