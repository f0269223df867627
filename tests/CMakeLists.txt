find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per room: tests/<room>/*.cpp.
foreach(room physics render app)
  file(GLOB ROOM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  if(ROOM_TESTS)
    add_executable(test_${room} ${ROOM_TESTS})
    target_link_libraries(test_${room} PRIVATE sandslider_render GTest::gtest GTest::gtest_main)
    sandslider_link_physics_whole(test_${room})
    target_compile_definitions(test_${room} PRIVATE
      SANDSLIDER_BINARY="$<TARGET_FILE:sandslider>"
      SANDSLIDER_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
    add_dependencies(test_${room} sandslider)
    gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endforeach()
