# libFuzzer targets for the readers of user files (fuzz_targets.h) and for what follows them and
# the app's parsers (fuzz_app_targets.h). Configured only with -DSANDSLIDER_FUZZ=ON and clang;
# scripts/fuzz.sh builds and runs them.
foreach(t scene state recording world sweep options)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  if(t STREQUAL "sweep" OR t STREQUAL "options")
    target_link_libraries(fuzz_${t} PRIVATE sandslider_app sandslider_render)
  endif()
  target_link_libraries(fuzz_${t} PRIVATE ZLIB::ZLIB)
  sandslider_link_physics_whole(fuzz_${t})
endforeach()
