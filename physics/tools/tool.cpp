#include "physics/tools/tool.h"

#include <nlohmann/json.hpp>

namespace ss {

void ToolWorkMeter::save(nlohmann::json& j) const {
  j["drive_work"] = drive_J_;
  j["imposed_work"] = imposed_J_;
}

void ToolWorkMeter::load(const nlohmann::json& j) {
  drive_J_ = j.at("drive_work");
  imposed_J_ = j.at("imposed_work");
}

}  // namespace ss
