add_subdirectory(neat)
add_subdirectory(project)
