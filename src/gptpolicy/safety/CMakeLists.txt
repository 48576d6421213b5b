# Every source of the room; new concepts need no edit here.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_safety ${sources})
target_link_libraries(gptpolicy_safety PUBLIC gptpolicy_motion nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::FCL PkgConfig::URDFDOM)
