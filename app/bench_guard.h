// What every `sandslider bench` case does around its work: a progress line, a log to stderr
// under the case's name, and the documented exits for what the work may throw (a blow-up:
// kSimulation; a bad scene or state file: kBadInput; anything else, the files: kOutput).
#pragma once

#include <iostream>
#include <string>

#include "app/common.h"
#include "physics/engine/world.h"
#include "physics/io/state_io.h"
#include "physics/scene/scene.h"

namespace ss::app {

// stderr lines "bench NAME: ..." unless quiet
inline auto bench_log(const std::string& name, bool quiet) {
  return [name, quiet](const std::string& s) {
    if (!quiet) std::cerr << "bench " << name << ": " << s << std::endl;
  };
}

template <class Work>
auto bench_guarded(Work&& work) -> decltype(work()) {
  try {
    return work();
  } catch (const SimulationError& e) {
    fail(kSimulation, e.what());
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  } catch (const StateFileError& e) {
    fail(kBadInput, e.what());
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
}

}  // namespace ss::app
