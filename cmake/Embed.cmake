# Build-time embedding: shaders (GLSL -> SPIR-V -> C array) and config files (JSON -> C++ string), so
# the binaries run from any directory.

# stereocast_add_shader(NAME <name> SOURCE <file.comp> PROGRAM <shader::Program> SHADING <n> SKIP <0|1>
#                       [PACKED <0|1|2>] [DEFINES A=1 ...] [DEPENDS headers...])
# appends the generated header to STEREOCAST_SPIRV_HEADERS and its typed key to STEREOCAST_SPIRV_TABLE
# (parent scope).
function(stereocast_add_shader)
  cmake_parse_arguments(S "" "NAME;SOURCE;PROGRAM;SHADING;SKIP;PACKED" "DEFINES;DEPENDS" ${ARGN})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${S_SOURCE})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/spirv/${S_NAME}.spv.h)
  set(defs "")
  foreach(d IN LISTS S_DEFINES)
    list(APPEND defs "-D${d}")
  endforeach()
  set(deps "")
  foreach(d IN LISTS S_DEPENDS)
    list(APPEND deps ${CMAKE_CURRENT_SOURCE_DIR}/${d})
  endforeach()
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/spirv
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.3 -I${CMAKE_CURRENT_SOURCE_DIR} ${defs}
            --vn ${S_NAME}_spv -o ${out} ${src}
    DEPENDS ${src} ${deps}
    COMMENT "glslang: ${S_SOURCE} -> ${S_NAME}.spv"
    VERBATIM)
  set(STEREOCAST_SPIRV_HEADERS ${STEREOCAST_SPIRV_HEADERS} ${out} PARENT_SCOPE)
  set(STEREOCAST_SPIRV_NAMES ${STEREOCAST_SPIRV_NAMES} ${S_NAME} PARENT_SCOPE)
  if(S_SKIP)
    set(skip true)
  else()
    set(skip false)
  endif()
  # PACKED: shader::VolumeLayout (spirv.hpp) in the order of its enumerators.
  set(layouts Texture3D Cubes8 Cubes16)
  if(NOT S_PACKED)
    set(S_PACKED 0)
  endif()
  list(GET layouts ${S_PACKED} layout)
  set(entry "{{Program::${S_PROGRAM}, ${S_SHADING}, ${skip}, VolumeLayout::${layout}}, \"${S_NAME}\", ${S_NAME}_spv}")
  set(STEREOCAST_SPIRV_TABLE ${STEREOCAST_SPIRV_TABLE} "${entry}" PARENT_SCOPE)
endfunction()

# stereocast_embed_files(OUTPUT <file.cpp> FUNCTION <c++ name> FILES <paths relative to source dir>)
# writes a C++ source that maps each file's relative path to its text.
function(stereocast_embed_files)
  cmake_parse_arguments(E "" "OUTPUT;FUNCTION" "FILES" ${ARGN})
  set(abs "")
  foreach(f IN LISTS E_FILES)
    list(APPEND abs ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  endforeach()
  add_custom_command(
    OUTPUT ${E_OUTPUT}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${E_OUTPUT} -DFUNCTION=${E_FUNCTION}
            -DBASE=${CMAKE_CURRENT_SOURCE_DIR} "-DFILES=${E_FILES}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
    DEPENDS ${abs} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
    COMMENT "embedding ${E_FUNCTION}"
    VERBATIM)
endfunction()
