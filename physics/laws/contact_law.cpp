#include "physics/laws/contact_law.h"

#include <cmath>
#include <cstdio>
#include <deque>
#include <stdexcept>

#include "physics/laws/cundall_strack.h"

namespace ss {

namespace {

// The laws, in the order `sandslider keys` lists their keys. One line per law.
std::vector<const LawSpec*> builtin_laws() {
  return {
      &cundall_strack_law(),
  };
}

struct Registry {
  std::vector<const LawSpec*> laws = builtin_laws();
  std::deque<LawSpec> added;  // stable addresses
  uint64_t generation = 0;
};
Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

const std::vector<const LawSpec*>& contact_laws() { return registry().laws; }

void add_contact_law(const LawSpec& spec) {
  Registry& r = registry();
  for (const LawKey& k : spec.keys)
    if (!(std::isfinite(k.lo) && std::isfinite(k.hi) && k.lo <= k.hi))
      throw std::logic_error("contact law \"" + std::string(spec.name) + "\": key " + std::string(k.name) +
                             " needs finite bounds lo <= hi");
  if (!spec.make) throw std::logic_error("contact law \"" + std::string(spec.name) + "\" has no make()");
  r.added.push_back(spec);
  const LawSpec* p = &r.added.back();
  bool replaced = false;
  for (auto& l : r.laws)
    if (l->name == spec.name) l = p, replaced = true;
  if (!replaced) r.laws.push_back(p);
  ++r.generation;
}

const LawSpec* find_contact_law(std::string_view name) {
  for (const LawSpec* l : contact_laws())
    if (l->name == name) return l;
  return nullptr;
}

uint64_t contact_laws_generation() { return registry().generation; }

double law_value(const ContactParams& p, std::string_view key) {
  if (auto it = p.values.find(key); it != p.values.end()) return it->second;
  for (const LawSpec* l : contact_laws())
    for (const LawKey& k : l->keys)
      if (k.name == key) return k.field ? k.field(const_cast<ContactParams&>(p)) : k.default_value;
  throw std::logic_error("no contact law declares the key [contact] " + std::string(key));
}

void law_bed_hash(const ContactParams& p, std::string& text, std::string& added) {
  const LawSpec* l = find_contact_law(p.law);
  if (!l) return;
  if (l->bed_hash) return l->bed_hash(p, text, added);
  for (const LawKey& k : l->keys) {
    char buf[64];
    const double v = k.field ? k.field(const_cast<ContactParams&>(p)) : law_value(p, k.name);
    std::snprintf(buf, sizeof buf, "%.17g", v);
    text += ';';
    text += k.name;
    text += '=';
    text += buf;
  }
}

std::unique_ptr<ContactLaw> make_contact_law(const ContactParams& p, double friction) {
  const LawSpec* l = find_contact_law(p.law);
  if (!l) {
    std::string known;
    for (const auto& k : contact_law_names()) known += (known.empty() ? "" : ", ") + k;
    throw std::runtime_error("unknown contact law \"" + p.law + "\" (known: " + known + ")");
  }
  return l->make(p, friction);
}

std::vector<std::string> contact_law_names() {
  std::vector<std::string> out;
  for (const LawSpec* l : contact_laws()) out.emplace_back(l->name);
  return out;
}

}  // namespace ss
