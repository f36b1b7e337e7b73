# Config files embedded into the binaries (presets work from any directory; files on disk override).
set(STEREOCAST_CONFIG_FILES
  tf/grayscale.json
  tf/phantom.json
  tf/ct-bone.json
  tf/ct-soft-tissue.json
  tf/mri.json
  tf/ct-bone-hu.json
  tf/ct-soft-tissue-hu.json
  tf/ct-chest-contrast-hu.json
  tf/ct-angio-hu.json
  tf/mr-angio.json
  hmd/vive.json
  hmd/paper.json
  bench/quick.json
  bench/paper.json
  bench/beyond.json
  bench/fidelity.json
  bench/speed.json
)
set(gen ${CMAKE_CURRENT_BINARY_DIR}/config_embedded.cpp)
stereocast_embed_files(OUTPUT ${gen} FUNCTION configFiles FILES ${STEREOCAST_CONFIG_FILES})
add_library(sc_config STATIC ${gen} ${PROJECT_SOURCE_DIR}/engine/io/config.cpp)
target_include_directories(sc_config PUBLIC ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(sc_config PUBLIC nlohmann_json::nlohmann_json)
add_library(stereocast::config ALIAS sc_config)
