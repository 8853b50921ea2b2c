add_subdirectory(neat)
add_subdirectory(project)
add_subdirectory(scheduler)
