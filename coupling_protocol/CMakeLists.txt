# lbfea::coupling — what fluid and solid share: case files and the run contract, HDF5/XDMF output,
# the coupling protocol and its shared-memory channel; and the orchestrator `lbfea`.
file(GLOB_RECURSE LBFEA_COUPLING_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/case/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/run/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/channel/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/errors/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/wire/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/endpoint/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/interface/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/contact/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/units/*.cpp)
add_library(lbfea_coupling STATIC ${LBFEA_COUPLING_SOURCES})
add_library(lbfea::coupling ALIAS lbfea_coupling)
target_include_directories(lbfea_coupling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lbfea_coupling
  PUBLIC nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE toml11::toml11 CLI11::CLI11 lbfea::hdf5 Boost::boost rt
          OpenMP::OpenMP_CXX)  # the near-contact pairs (contact/near_contact.cpp) in parallel

add_executable(lbfea orchestrator/main.cpp)
file(GLOB LBFEA_ORCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/orchestrator/detail/*.cpp)
target_sources(lbfea PRIVATE ${LBFEA_ORCH_SOURCES})
target_link_libraries(lbfea PRIVATE lbfea::coupling CLI11::CLI11 toml11::toml11)

add_subdirectory(bench)
