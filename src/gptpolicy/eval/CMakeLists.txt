# Every source of the room; new concepts need no edit here.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_eval ${sources})
target_link_libraries(gptpolicy_eval PUBLIC gptpolicy_sim gptpolicy_context PkgConfig::SQLITE3)
