add_subdirectory(render)
add_subdirectory(profile)
add_subdirectory(preview)
