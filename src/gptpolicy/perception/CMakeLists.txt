# Debian's component packages (libopencv-core-dev, ...) ship no CMake config; find them directly.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(component core imgproc imgcodecs)
  find_library(OPENCV_${component}_LIBRARY opencv_${component} REQUIRED)
endforeach()
add_library(gptpolicy_perception camera.cpp image.cpp triangulation.cpp)
target_include_directories(gptpolicy_perception SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(gptpolicy_perception PUBLIC gptpolicy_geometry nlohmann_json::nlohmann_json
  PRIVATE ${OPENCV_core_LIBRARY} ${OPENCV_imgproc_LIBRARY} ${OPENCV_imgcodecs_LIBRARY})
