cmake_minimum_required(VERSION 3.25)
project(stereocast VERSION 0.1.0 LANGUAGES CXX)

option(STEREOCAST_TESTS "Build the GoogleTest suite" OFF)
option(STEREOCAST_FUZZ "Build the libFuzzer targets (clang; sanitizers on everything)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Vulkan REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(glfw3 CONFIG REQUIRED)
# Debian 12's NIFTIConfig.cmake points at /usr/lib/libznz.so.3.0.0, which the packages install under
# the multiarch directory: find niftilib's libraries directly.
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_package(GDCM CONFIG REQUIRED)
# Teem (NRRD) ships no usable CMake package in Debian: its library and headers directly.
find_library(TEEM_LIBRARY teem REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
if(STEREOCAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STEREOCAST_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()
# vulkan.hpp: construct through the loader's exported symbols; errors surface as exceptions that
# engine/vk/check.hpp turns into sc::Error with file and line.
add_compile_definitions(VULKAN_HPP_NO_CONSTRUCTORS VULKAN_HPP_NO_SPACESHIP_OPERATOR)

include(cmake/Embed.cmake)
add_subdirectory(shaders)
add_subdirectory(config)
add_subdirectory(engine)
add_subdirectory(apps)

if(STEREOCAST_FUZZ)
  add_subdirectory(fuzz)
endif()

if(STEREOCAST_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
