# ctest: configures relalt with one dependency hidden (CMAKE_DISABLE_FIND_PACKAGE_<DEP>) and checks
# that the configure fails with the one line that names what to install (CMakeLists.txt), rather
# than CMake's generic page about package configuration files.
# cmake -DSRC=<relalt source> -DBIN=<scratch dir> -DDEP=Eigen3|OpenCV -DEXPECT=<regex> -P this
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -DCMAKE_DISABLE_FIND_PACKAGE_${DEP}=ON
                        -DRELALT_BUILD_TESTS=OFF
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
file(REMOVE_RECURSE ${BIN})
if(rc EQUAL 0)
  message(FATAL_ERROR "configure with ${DEP} hidden succeeded")
endif()
if(NOT err MATCHES "${EXPECT}")
  message(FATAL_ERROR "configure with ${DEP} hidden did not say '${EXPECT}':\n${err}")
endif()
if(err MATCHES "Could not find a package configuration file")
  message(FATAL_ERROR "configure with ${DEP} hidden printed CMake's generic message:\n${err}")
endif()
# CMake wraps a FATAL_ERROR's text as indented lines after "CMake Error at ...": exactly one here.
string(REGEX MATCHALL "\n  [^\n]+" lines "${err}")
list(LENGTH lines n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one line of error text, got ${n}:\n${err}")
endif()
message(STATUS "ok: ${err}")
