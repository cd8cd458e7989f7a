# hac::mapping: grids, map and instance files, layouts, 3D occupancy. Knows nothing of actors.
# OctoMap and DynamicEDT3D stay PRIVATE: occupancy3d.hpp hides them behind a pimpl.
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(octomap REQUIRED)        # imported target `octomap` (links octomath)
find_package(dynamicEDT3D REQUIRED)   # imported target `dynamicedt3d`

hac_add_module(mapping
  SOURCES
    hac/mapping/text_file.cpp
    hac/mapping/movingai.cpp
    hac/mapping/lorr.cpp
    hac/mapping/map_stats.cpp
    hac/mapping/warehouse_generator.cpp
    hac/mapping/occupancy3d.cpp
  PRIVATE_DEPS
    nlohmann_json::nlohmann_json
    ZLIB::ZLIB
    octomap
    dynamicedt3d)
# OctoMap's iterators trip GCC 12's -Wnull-dereference when inlined into the adapter; the
# warning is about OctoMap's code, so it is silenced for this one file only.
set_source_files_properties(hac/mapping/occupancy3d.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
