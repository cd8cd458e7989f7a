add_subdirectory(hacfrl)
