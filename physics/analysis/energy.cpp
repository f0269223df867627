#include "physics/analysis/energy.h"

#include <algorithm>
#include <cmath>

#include "physics/laws/contact_law.h"
#include "physics/tools/tool.h"
#include "physics/engine/world.h"

namespace ss {

namespace {

// One touching pair, as the law gives it (PairEnergy): del = x_i - x_j, vr = v_i - v_j, radj = 0
// for a plane wall.
PairEnergy contact_terms(const ContactLaw& law, double dx, double dy, double radi, double radj, double vrx,
                         double vry, double wi, double wj, const PairHistory& h) {
  const PairInput in{dx, dy, dx * dx + dy * dy, radi, radj, vrx, vry, wi, wj, 0.0};
  PairEnergy e;
  law.pair_energy(in, h, e);
  return e;
}

// Visits every touching contact: f(terms).
template <class F>
void for_each_contact(const World& w, const Tool* tool, bool all_grain_pairs, F&& f) {
  const GrainState& g = w.grains;
  const Scene& sc = w.scene();
  // the laws of the run: the grains' (contact.friction), a tool's (its own mu)
  const auto law = make_contact_law(sc.contact, sc.contact.friction);
  auto grain_pair = [&](uint32_t i, uint32_t j, const PairHistory& h) {
    const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j];
    const double rs = g.r[i] + g.r[j];
    if (dx * dx + dy * dy >= rs * rs) return;
    f(contact_terms(*law, dx, dy, g.r[i], g.r[j], g.vx[i] - g.vx[j], g.vy[i] - g.vy[j], g.w[i], g.w[j], h));
  };
  if (all_grain_pairs) {
    // list and set-aside pairs alike (states at the start and the end)
    for (const auto& p : w.neighbors.touching_pairs()) grain_pair(p.i, p.j, p.h);
  } else {
    // the list only: a pair set aside has both grains frozen, so it dissipates nothing
    const auto& nl = w.neighbors;
    for (uint32_t i : nl.rows)
      for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k)
        if (nl.hist[k].touching) grain_pair(i, nl.j[k], nl.hist[k]);
  }
  if (w.walls) {
    for (int side = 0; side < 2; ++side) {
      const double xw = side == 0 ? w.wall_xlo : w.wall_xhi;
      for (const auto& [i, h] : w.wall_hist[side]) {
        if (!h.touching) continue;
        const double dx = g.x[i] - xw;
        if (std::fabs(dx) >= g.r[i]) continue;
        f(contact_terms(*law, dx, 0.0, g.r[i], 0.0, g.vx[i], g.vy[i], g.w[i], 0.0, h));
      }
    }
  }
  if (tool) {
    const auto tool_law = make_contact_law(sc.contact, tool->grain_friction());
    for (const auto& p : tool->pairs()) {
      if (!p.h.touching) continue;
      const ToolDisk dk = tool->disk(p.disk);
      const uint32_t i = p.grain;
      const double rk = dk.r_m;
      const double dx = g.x[i] - dk.x_m, dy = g.y[i] - dk.y_m;
      if (dx * dx + dy * dy >= (g.r[i] + rk) * (g.r[i] + rk)) continue;
      f(contact_terms(*tool_law, dx, dy, g.r[i], rk, g.vx[i] - dk.vx_m_s, g.vy[i] - dk.vy_m_s, g.w[i], dk.omega_rad_s,
                      p.h));
    }
  }
}

double grain_ke(const GrainState& g, uint32_t i) {
  const double rot = g.inv_I[i] > 0 ? 0.5 * g.w[i] * g.w[i] / g.inv_I[i] : 0.0;
  return 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]) + rot;
}

}  // namespace

EnergyState energy_state(const World& w, const Tool* s) {
  EnergyState e;
  const GrainState& g = w.grains;
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.fixed[i]) continue;
    e.kinetic_J += grain_ke(g, static_cast<uint32_t>(i));
    e.potential_J += g.m[i] * w.gravity() * g.y[i];
  }
  if (s) {
    e.kinetic_J += s->kinetic_energy_J();
    e.potential_J += s->potential_energy_J(w.gravity());
  }
  for_each_contact(w, s, true, [&](const PairEnergy& t) {
    e.elastic_J += t.elastic;
    e.elastic_t_J += t.elastic_t;
  });
  return e;
}

double dissipation_power(const World& w, const Tool* s) {
  double p = 0;
  for_each_contact(w, s, false, [&](const PairEnergy& t) { p += t.power; });
  return p;
}

void EnergyAccount::note_freeze_zone(const World& w) {
  // A rebuild freezes the active grains outside the region; until then the region and the grains
  // move less than skin/2 each, so those are within one skin of an edge now.
  edge_grains_.clear();
  edge_ke_.clear();
  const ActiveRegion& reg = w.region;
  if (reg.all()) return;
  const GrainState& g = w.grains;
  const double skin = w.neighbors.skin();
  for (uint32_t i : g.active_list) {
    if (g.x[i] > reg.xlo + skin && g.x[i] < reg.xhi - skin) continue;
    edge_grains_.push_back(i);
    edge_ke_.push_back(grain_ke(g, i));
  }
}

void EnergyAccount::begin(const World& w, const Tool* s) {
  start_ = energy_state(w, s);
  dissipated_ = window_loss_ = 0;
  tally_ = w.grain_law().has_energy();  // the dissipation tally needs the law's energy()
  last_power_ = tally_ ? dissipation_power(w, s) : 0.0;
  work_ = s ? s->make_work_meter() : std::make_unique<ToolWorkMeter>();
  work_->begin(w);
  steps_ = 0;
  last_builds_ = w.neighbors.builds;
  note_freeze_zone(w);
}

void EnergyAccount::after_step(const World& w, const Tool* s) {
  const double dt = w.dt();
  if (s && work_) work_->after_step(w);
  if (tally_) {
    const double p = dissipation_power(w, s);
    dissipated_ += 0.5 * (last_power_ + p) * dt;
    last_power_ = p;
  }
  if (w.neighbors.builds != last_builds_) {
    const GrainState& g = w.grains;
    for (size_t k = 0; k < edge_grains_.size(); ++k)
      if (!g.active[edge_grains_[k]]) window_loss_ += edge_ke_[k];
    last_builds_ = w.neighbors.builds;
  }
  note_freeze_zone(w);
  ++steps_;
}

EnergyReport EnergyAccount::report(const World& w, const Tool* s) const {
  const EnergyState now = energy_state(w, s);
  EnergyReport r;
  r.drive_work_J = work_ ? work_->drive_work_J() : 0.0;
  r.imposed_work_J = work_ ? work_->imposed_work_J() : 0.0;
  r.gravity_work_J = -(now.potential_J - start_.potential_J);
  r.delta_kinetic_J = now.kinetic_J - start_.kinetic_J;
  r.delta_elastic_J = now.elastic_J - start_.elastic_J;
  r.dissipated_residual_J =
      r.drive_work_J + r.imposed_work_J + r.gravity_work_J - r.delta_kinetic_J - r.delta_elastic_J;
  // the tangential springs' energy change is in the power integral: take it out
  r.dissipated_contacts_J = dissipated_ - (now.elastic_t_J - start_.elastic_t_J);
  r.window_loss_J = window_loss_;
  r.tally_available = tally_;
  r.balance_error_J = tally_ ? r.dissipated_residual_J - r.dissipated_contacts_J - r.window_loss_J : 0.0;
  r.energy_in_J = std::fabs(r.drive_work_J) + std::fabs(r.imposed_work_J) + std::fabs(r.gravity_work_J);
  const double scale = std::max(r.energy_in_J, std::fabs(r.dissipated_contacts_J));
  r.relative_error = scale > 0 ? r.balance_error_J / scale : 0.0;
  r.steps = steps_;
  return r;
}

nlohmann::json EnergyReport::to_json() const {
  return {{"drive_work_J", drive_work_J},
          {"imposed_work_J", imposed_work_J},
          {"gravity_work_J", gravity_work_J},
          {"delta_kinetic_J", delta_kinetic_J},
          {"delta_elastic_J", delta_elastic_J},
          {"dissipated_residual_J", dissipated_residual_J},
          {"dissipated_contacts_J", tally_available ? nlohmann::json(dissipated_contacts_J) : nlohmann::json(nullptr)},
          {"window_loss_J", window_loss_J},
          {"balance_error_J", tally_available ? nlohmann::json(balance_error_J) : nlohmann::json(nullptr)},
          {"energy_in_J", energy_in_J},
          {"relative_error", tally_available ? nlohmann::json(relative_error) : nlohmann::json(nullptr)},
          {"steps", steps}};
}

nlohmann::json EnergyAccount::save() const {
  nlohmann::json j = {{"start", {start_.kinetic_J, start_.potential_J, start_.elastic_J, start_.elastic_t_J}},
          {"dissipated", dissipated_},
          {"window_loss", window_loss_},
          {"last_power", last_power_},
          {"steps", steps_},
          {"last_builds", last_builds_},
          {"tally", tally_},
          {"edge_grains", edge_grains_},
          {"edge_ke", edge_ke_}};
  // the works and the meter's last readings (keys "drive_work", "imposed_work" and the meter's own)
  if (work_)
    work_->save(j);
  else
    ToolWorkMeter().save(j);
  return j;
}

void EnergyAccount::load(const nlohmann::json& j, const Tool* t) {
  const auto& st = j.at("start");
  start_ = EnergyState{st.at(0), st.at(1), st.at(2), st.at(3)};
  dissipated_ = j.at("dissipated");
  window_loss_ = j.at("window_loss");
  last_power_ = j.at("last_power");
  work_ = t ? t->make_work_meter() : std::make_unique<ToolWorkMeter>();
  work_->load(j);
  steps_ = j.at("steps");
  last_builds_ = j.at("last_builds");
  tally_ = j.at("tally");
  edge_grains_ = j.at("edge_grains").get<std::vector<uint32_t>>();
  edge_ke_ = j.at("edge_ke").get<std::vector<double>>();
}

}  // namespace ss
