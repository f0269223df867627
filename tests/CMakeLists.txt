find_package(GTest REQUIRED)
include(GoogleTest)

# Every test runs with OMP_WAIT_POLICY=passive: the tests that step worlds on 2 and 3 OpenMP
# threads (test_threads.cpp) check bits, not speed, and with libgomp's default spinning barriers a
# 3-thread world beside another test on two cores took 21 s instead of 2 s here and over 300 s
# (the timeout) in CI; passive, 3 s (docs/performance.md, "Two threads").
set(SANDSLIDER_TEST_ENV OMP_WAIT_POLICY=passive)

# One test executable per room: tests/<room>/*.cpp, linked with the libraries that room's tests
# call (the app tests call app/ functions in-process as well as running the binary; the physics
# tests include the engine benchmark's LAMMPS files, bench/).
set(TEST_LIBS_physics sandslider_render sandslider_bench)
set(TEST_LIBS_render sandslider_render)
set(TEST_LIBS_app sandslider_app)
foreach(room physics render app)
  file(GLOB ROOM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  if(ROOM_TESTS)
    add_executable(test_${room} ${ROOM_TESTS})
    target_link_libraries(test_${room} PRIVATE ${TEST_LIBS_${room}} sandslider_physics GTest::gtest GTest::gtest_main)
    target_compile_definitions(test_${room} PRIVATE
      SANDSLIDER_BINARY="$<TARGET_FILE:sandslider>")
    add_dependencies(test_${room} sandslider)
    gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT ${SANDSLIDER_TEST_ENV})
  endif()
endforeach()

# The viewer's API tests (tests/app/test_serve.cpp) talk to `sandslider serve` with httplib's client.
if(TARGET test_app)
  target_link_libraries(test_app PRIVATE PkgConfig::HTTPLIB)
endif()

# Physics that must emerge (ripples): whole runs of small scenes, minutes each, so they get their
# own executable, a longer timeout and the label "emergent" (`ctest -L emergent` / `-LE emergent`).
file(GLOB EMERGENT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/emergent/*.cpp)
if(EMERGENT_TESTS)
  add_executable(test_emergent ${EMERGENT_TESTS})
  target_link_libraries(test_emergent PRIVATE sandslider_physics GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_emergent PRIVATE SANDSLIDER_BINARY="$<TARGET_FILE:sandslider>")
  add_dependencies(test_emergent sandslider)
  gtest_discover_tests(test_emergent DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 2400 LABELS emergent
                      ENVIRONMENT ${SANDSLIDER_TEST_ENV})
endif()

# The cluster path for real (scripts/slurm_local.sh): a single-node Slurm on this machine, the
# sweep's beds.slurm and sweep.slurm submitted with sbatch, one task cancelled and resubmitted,
# collect against a local sweep. Skipped (exit 77) without the slurm packages or root.
add_test(NAME Sweep.SlurmCluster COMMAND ${CMAKE_SOURCE_DIR}/scripts/slurm_local.sh $<TARGET_FILE:sandslider>)
set_tests_properties(Sweep.SlurmCluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 ENVIRONMENT "${SANDSLIDER_TEST_ENV}")
