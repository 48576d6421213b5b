find_library(OPENCV_videoio_LIBRARY opencv_videoio REQUIRED)
add_library(gptpolicy_record run_recorder.cpp viewer.cpp)
target_include_directories(gptpolicy_record SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(gptpolicy_record PUBLIC gptpolicy_protocol
  PRIVATE ${OPENCV_core_LIBRARY} ${OPENCV_imgcodecs_LIBRARY} ${OPENCV_videoio_LIBRARY})
