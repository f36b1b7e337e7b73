# libFuzzer targets, one per parser. Configure a separate build with clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DSTEREOCAST_FUZZ=ON && cmake --build build-fuzz --target fuzz
# scripts/fuzz.sh does that and runs each target for a fixed time.
set(STEREOCAST_FUZZ_TARGETS nrrd nifti dicom metaimage vtk slc raw tf hmd gltf)
# The scratch file's extension per target: parsers that go by the name (niftilib opens only .nii,
# .nii.gz, .hdr, .img; without one fuzz_nifti never reached the parser) see a file of their format.
set(suffix_nrrd .nrrd)
set(suffix_nifti .nii.gz)
set(suffix_dicom .dcm)
set(suffix_metaimage .mhd)
set(suffix_vtk .vtk)
set(suffix_slc .slc)
set(suffix_raw .raw)
set(suffix_tf .json)
set(suffix_hmd .json)
set(suffix_gltf .glb) # the loader tells .gltf from .glb by content
add_custom_target(fuzz)
set(index 0)
foreach(name IN LISTS STEREOCAST_FUZZ_TARGETS)
  add_executable(fuzz_${name} fuzz_loader.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE STEREOCAST_FUZZ_FORMAT=${index}
                             STEREOCAST_FUZZ_SUFFIX="-${name}${suffix_${name}}")
  target_link_libraries(fuzz_${name} PRIVATE sc_volume sc_stereo sc_mesh)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(fuzz fuzz_${name})
  math(EXPR index "${index} + 1")
endforeach()
