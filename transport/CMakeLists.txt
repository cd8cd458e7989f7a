# hac::transport_shm: the shared-memory transport between processes (iceoryx 2.0). iceoryx
# stays PRIVATE: the public headers hide it behind a pimpl (detail::ShmLink).
find_package(iceoryx_hoofs CONFIG REQUIRED)
find_package(iceoryx_posh CONFIG REQUIRED)

hac_add_module(transport_shm
  SOURCES
    hac/transport/batch_format.cpp
    hac/transport/name_lock.cpp
    hac/transport/roudi_guard.cpp
    hac/transport/shm_transport.cpp
  PUBLIC_DEPS hac::runtime
  PRIVATE_DEPS iceoryx_posh::iceoryx_posh iceoryx_hoofs::iceoryx_hoofs)

# RoudiGuard starts RouDi with this config: from the source tree, or once installed.
install(FILES roudi.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/hacfrl)
target_compile_definitions(hac_transport_shm PRIVATE
  HAC_TRANSPORT_SOURCE_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/roudi.toml"
  HAC_TRANSPORT_INSTALLED_CONFIG="${CMAKE_INSTALL_FULL_DATADIR}/hacfrl/roudi.toml")
# iceoryx's cxx::expected accessors trip GCC 12's -Wnull-dereference once inlined into the
# adapter (the warning is about iceoryx's code), so it is silenced for that file only.
set_source_files_properties(hac/transport/shm_transport.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
