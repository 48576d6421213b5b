# Every source of the room; new concepts need no edit here.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_safety ${sources})
target_link_libraries(gptpolicy_safety PUBLIC gptpolicy_motion nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::FCL PkgConfig::URDFDOM)
# The plan check runs per sample of every plan (issue 16: at most 1 ms per 0.3 m move): Eigen's
# small fixed-size products vectorize at -O3.
target_compile_options(gptpolicy_safety PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
