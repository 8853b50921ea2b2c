add_subdirectory(neat)
