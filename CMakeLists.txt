cmake_minimum_required(VERSION 3.22)
project(sandslider VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

option(SANDSLIDER_TESTS "Build the test suite" ON)
# Sanitizer builds (docs/errors.md): the CMake preset "asan" (CMakePresets.json) turns on
# SANDSLIDER_SANITIZE; SANDSLIDER_FUZZ builds the libFuzzer targets of tests/fuzz (clang only).
option(SANDSLIDER_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SANDSLIDER_FUZZ "Build the libFuzzer targets in tests/fuzz (clang, with ASan + UBSan)" OFF)
if(SANDSLIDER_SANITIZE OR SANDSLIDER_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SANDSLIDER_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SANDSLIDER_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(box2d REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # recordings (physics/io/recording.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GL REQUIRED IMPORTED_TARGET gl)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(AV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++ plplot)
pkg_check_modules(READLINE REQUIRED IMPORTED_TARGET readline)  # sandslider shell (app/cmd_shell.cpp)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # sandslider serve (app/serve.cpp)

# Each room is one library; a file added to a room (or to a folder inside it: physics/engine,
# physics/laws, ...) is picked up by the glob (re-run cmake).
# A room with no .cpp yet is an interface library, so the tree builds at every stage.
function(sandslider_room name)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${name}/*.cpp)
  if(srcs)
    add_library(sandslider_${name} STATIC ${srcs})
    set(SANDSLIDER_${name}_SCOPE PUBLIC PARENT_SCOPE)
  else()
    add_library(sandslider_${name} INTERFACE)
    set(SANDSLIDER_${name}_SCOPE INTERFACE PARENT_SCOPE)
  endif()
endfunction()

sandslider_room(physics)
target_include_directories(sandslider_physics ${SANDSLIDER_physics_SCOPE} ${CMAKE_SOURCE_DIR})
target_link_libraries(sandslider_physics ${SANDSLIDER_physics_SCOPE} box2d::box2d tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json Threads::Threads ZLIB::ZLIB)
target_compile_definitions(sandslider_physics ${SANDSLIDER_physics_SCOPE}
  SANDSLIDER_VERSION="${PROJECT_VERSION}"
  SANDSLIDER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The engine's math: sqrt without the errno branch (the pair loop's sqrt and division vectorize),
# and no FMA contraction, so that a build for a newer ISA computes the same bits
# (docs/performance.md). The default ISA stays baseline x86-64.
target_compile_options(sandslider_physics PRIVATE -fno-math-errno -ffp-contract=off)
# run.threads > 1 (World::step): OpenMP if the compiler has it, else the threads' shares run one
# after the other (same results).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(sandslider_physics ${SANDSLIDER_physics_SCOPE} OpenMP::OpenMP_CXX)
endif()

sandslider_room(render)
target_link_libraries(sandslider_render ${SANDSLIDER_render_SCOPE} sandslider_physics PkgConfig::PNG PkgConfig::OSMESA
                      PkgConfig::EGL PkgConfig::GL PkgConfig::FREETYPE PkgConfig::AV)

sandslider_room(bench)
target_link_libraries(sandslider_bench ${SANDSLIDER_bench_SCOPE} sandslider_physics sandslider_render)

# app/ is a library too (the commands, the shell, sweeps, figures), so that the tests call its
# functions in-process; the executable is app/main.cpp on top of it.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/*.cpp)
list(REMOVE_ITEM APP_SOURCES ${CMAKE_SOURCE_DIR}/app/main.cpp)
add_library(sandslider_app STATIC ${APP_SOURCES})
target_link_libraries(sandslider_app PUBLIC sandslider_render sandslider_bench CLI11::CLI11 PkgConfig::PLPLOT
                      PkgConfig::READLINE)
add_executable(sandslider ${CMAKE_SOURCE_DIR}/app/main.cpp)
# Contact laws are an explicit list (physics/laws/contact_law.cpp), so the physics archive links
# like any other. The old name stays for tests/fuzz/CMakeLists.txt: a plain link now.
function(sandslider_link_physics_whole target)
  target_link_libraries(${target} PRIVATE sandslider_physics)
endfunction()
target_link_libraries(sandslider PRIVATE sandslider_app)
# The viewer's page (app/web/*) compiled into the binary, so that `sandslider serve` works from an
# installed or moved binary with no source tree and no network.
file(GLOB WEB_ASSETS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/web/*)
set(WEB_ASSETS_CPP ${CMAKE_BINARY_DIR}/generated/web_assets.cpp)
add_custom_command(OUTPUT ${WEB_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_SOURCE_DIR}/app/web -DOUT=${WEB_ASSETS_CPP} -P ${CMAKE_SOURCE_DIR}/app/web_embed.cmake
  DEPENDS ${WEB_ASSETS} ${CMAKE_SOURCE_DIR}/app/web_embed.cmake
  COMMENT "Embedding the viewer's page (app/web)")
target_sources(sandslider PRIVATE ${WEB_ASSETS_CPP})
target_link_libraries(sandslider PRIVATE PkgConfig::HTTPLIB)

if(SANDSLIDER_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SANDSLIDER_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
