cmake_minimum_required(VERSION 3.16)
project(tessera VERSION 0.1.0 LANGUAGES CXX)

# One catkin package, two builds:
#  - with catkin found (and TESSERA_WITH_ROS not OFF): core library + ROS nodes + rostests;
#  - with -DTESSERA_WITH_ROS=OFF or no catkin: the core library, its gtests, benchmarks and tools
#    with plain CMake and GoogleTest, so the numerical work never waits on ROS.
# Sources are picked up per folder (core/src/<area>/*.cpp, test/<area>/*.cpp, bench/*.cpp,
# tools/*.cpp, nodes/*.cpp): adding a file needs no edit here.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O2 and an instruction set every x86-64 has (no -march=native: CI machines differ).
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(TESSERA_ARCH_FLAGS "" CACHE STRING "Extra code-generation flags, e.g. -march=x86-64-v2")

# catkin is looked for only when ROS is wanted (finding it runs Python that a core-only machine lacks).
if(NOT DEFINED TESSERA_WITH_ROS OR TESSERA_WITH_ROS)
  find_package(catkin QUIET COMPONENTS
    roscpp rosbag std_msgs std_srvs geometry_msgs sensor_msgs rosgraph_msgs tf2_ros message_generation)
endif()
if(catkin_FOUND)
  set(_ros_default ON)
else()
  set(_ros_default OFF)
endif()
option(TESSERA_WITH_ROS "Build the ROS nodes and rostests (needs catkin)" ${_ros_default})
if(TESSERA_WITH_ROS AND NOT catkin_FOUND)
  message(FATAL_ERROR "TESSERA_WITH_ROS=ON but catkin (or one of its components) was not found; "
                      "run scripts/bootstrap or configure with -DTESSERA_WITH_ROS=OFF")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PNG REQUIRED)

# ---------------------------------------------------------------------------------------------------
# ROS package set-up (message/service generation must precede catkin_package).
if(TESSERA_WITH_ROS)
  add_service_files(DIRECTORY srv FILES Step.srv)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)
  catkin_package(
    INCLUDE_DIRS core/include
    LIBRARIES tessera_common
    CATKIN_DEPENDS roscpp rosbag std_msgs std_srvs geometry_msgs sensor_msgs rosgraph_msgs tf2_ros
                   message_runtime)
  set(TESSERA_BIN_DIR ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  set(TESSERA_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
endif()

# ---------------------------------------------------------------------------------------------------
# Core: one library per capability folder (core/src/<area>/ -> tessera_<area>), no ROS headers,
# warnings are errors. An area links only the areas and packages it needs, so a test or tool that
# uses one area builds only that area. tessera_core is all of them, for nodes, tools and benchmarks.
add_library(tessera_core INTERFACE)
function(tessera_area area)
  cmake_parse_arguments(A "" "" "DEPS;INCLUDES" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/${area}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_library(tessera_${area} ${sources})
  target_include_directories(tessera_${area} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/core/include>)
  target_include_directories(tessera_${area} SYSTEM PUBLIC ${A_INCLUDES})
  target_link_libraries(tessera_${area} PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX ${A_DEPS})
  target_compile_options(tessera_${area} PRIVATE -Wall -Wextra -Werror ${TESSERA_ARCH_FLAGS})
  target_compile_definitions(tessera_${area} PUBLIC TESSERA_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  set_target_properties(tessera_${area} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(tessera_core INTERFACE tessera_${area})
endfunction()

tessera_area(common)
tessera_area(mesh   DEPS tessera_common)
tessera_area(scene  DEPS tessera_common yaml-cpp)
tessera_area(sim    DEPS tessera_common)
# CHOLMOD (SuiteSparse, Debian's libsuitesparse-dev) through Eigen's CholmodSupport: its supernodal
# Cholesky is the fast direct solver (dense BLAS kernels on the supernodes).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
tessera_area(solve  DEPS tessera_common ${CHOLMOD_LIBRARY} INCLUDES ${CHOLMOD_INCLUDE_DIR})
tessera_area(tissue DEPS tessera_mesh tessera_solve tessera_scene)
tessera_area(fluid  DEPS tessera_mesh tessera_sim tessera_scene)
tessera_area(muscle DEPS tessera_common tessera_scene)
find_package(fcl REQUIRED)   # imported target `fcl` (pkg-config's flags would force -std=c++11)
tessera_area(collide DEPS tessera_mesh tessera_scene tessera_tissue fcl)
# The core uses only OpenCV's core and imgproc (libopencv-dev, ~700 MB, is needed only by the ROS
# build's cv_bridge); Debian ships no CMake config or .pc for that subset, so it is linked by name.
find_path(OPENCV_INCLUDE_DIR opencv2/imgproc.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_CORE_LIBRARY opencv_core REQUIRED)
find_library(OPENCV_IMGPROC_LIBRARY opencv_imgproc REQUIRED)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/render)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)   # no CMake config ships for OSMesa
  tessera_area(render DEPS tessera_mesh tessera_scene PkgConfig::OSMESA PNG::PNG
               ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY} INCLUDES ${OPENCV_INCLUDE_DIR})
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/vision)
  set(_vision_deps tessera_mesh tessera_scene ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY})
  if(TARGET tessera_render)
    list(APPEND _vision_deps tessera_render)
  endif()
  tessera_area(vision DEPS ${_vision_deps} INCLUDES ${OPENCV_INCLUDE_DIR})
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/rigid)
  find_package(Bullet REQUIRED)   # MODULE mode: absolute paths (Bullet's own config is broken on Debian)
  find_package(urdfdom REQUIRED)
  tessera_area(rigid DEPS tessera_mesh tessera_muscle tessera_scene ${BULLET_LIBRARIES} ${urdfdom_LIBRARIES}
               INCLUDES ${BULLET_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
endif()

# world: composes a scene's components into a running simulation.
tessera_area(world DEPS tessera_scene tessera_sim tessera_tissue tessera_collide tessera_fluid tessera_render)

# An executable whose file is `output` and whose CMake target is `target` (the two differ for tools
# and nodes, whose file names may equal a library target's, e.g. the tessera_sim node).
function(tessera_executable target output)
  add_executable(${target} ${ARGN})
  target_link_libraries(${target} PRIVATE tessera_core)
  target_compile_options(${target} PRIVATE -Wall -Wextra ${TESSERA_ARCH_FLAGS})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${output} RUNTIME_OUTPUT_DIRECTORY ${TESSERA_BIN_DIR})
endfunction()

# Command-line tools (mesh generators, converters, scene runner): tools/<name>.cpp -> target
# tool_<name>, executable <name>.
file(GLOB TESSERA_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
foreach(src ${TESSERA_TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  tessera_executable(tool_${name} ${name} ${src})
endforeach()

# Benchmarks: bench/<name>.cpp -> bench_<name>. They print figures; they are not tests.
file(GLOB TESSERA_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
foreach(src ${TESSERA_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  tessera_executable(bench_${name} bench_${name} ${src})
endforeach()

# ---------------------------------------------------------------------------------------------------
# Core gtests: one executable per area (test/<area>/*.cpp), every test case its own ctest test.
enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB TESSERA_TEST_AREAS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/test/*)
foreach(dir ${TESSERA_TEST_AREAS})
  get_filename_component(area ${dir} NAME)
  file(GLOB area_sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
  if(area STREQUAL "ros" OR NOT area_sources)
    continue()
  endif()
  add_executable(test_${area} ${area_sources})
  if(TARGET tessera_${area})
    target_link_libraries(test_${area} PRIVATE tessera_${area})
  else()
    target_link_libraries(test_${area} PRIVATE tessera_core)
  endif()
  target_link_libraries(test_${area} PRIVATE GTest::gtest GTest::gtest_main)
  target_compile_options(test_${area} PRIVATE -Wall -Wextra)
  target_compile_definitions(test_${area} PRIVATE TESSERA_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}/test")
  gtest_discover_tests(test_${area} TEST_PREFIX "${area}." DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS core TIMEOUT 600)
  list(APPEND TESSERA_TEST_TARGETS test_${area})
endforeach()
add_custom_target(tessera_tests DEPENDS ${TESSERA_TEST_TARGETS})

# ---------------------------------------------------------------------------------------------------
# ROS nodes (thin adapters) and rostests.
if(TESSERA_WITH_ROS)
  file(GLOB TESSERA_NODE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.cpp)
  foreach(src ${TESSERA_NODE_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    tessera_executable(node_${name} ${name} ${src})
    target_include_directories(node_${name} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(node_${name} PRIVATE ${catkin_LIBRARIES})
    add_dependencies(node_${name} ${PROJECT_NAME}_generate_messages_cpp)
    list(APPEND TESSERA_NODE_TARGETS node_${name})
  endforeach()
  # cv_bridge (sensor_msgs/Image <-> cv::Mat) only for the tracker node: its CMake config links every
  # OpenCV library of libopencv-dev, which the other nodes do not need.
  if(TARGET node_tool_tracker)
    find_package(cv_bridge REQUIRED)
    target_include_directories(node_tool_tracker SYSTEM PRIVATE ${cv_bridge_INCLUDE_DIRS})
    target_link_libraries(node_tool_tracker PRIVATE ${cv_bridge_LIBRARIES})
  endif()

  find_package(rostest REQUIRED)
  file(GLOB TESSERA_ROSTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/*.test)
  foreach(launch ${TESSERA_ROSTESTS})
    get_filename_component(name ${launch} NAME_WE)
    add_rostest_gtest(rostest_${name} ${launch} ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/${name}_rostest.cpp)
    target_include_directories(rostest_${name} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(rostest_${name} tessera_core ${catkin_LIBRARIES})
    add_dependencies(rostest_${name} ${TESSERA_NODE_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
    add_dependencies(tessera_tests rostest_${name})
  endforeach()
endif()
