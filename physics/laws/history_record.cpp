#include "physics/laws/history_record.h"

#include <cstddef>
#include <cstring>

#include "physics/laws/contact_law.h"

namespace ss {

void put_history(char* at, const PairHistory& h) {
  std::memcpy(at + offsetof(DiskHistory, sx), &h.sx, sizeof h.sx);
  std::memcpy(at + offsetof(DiskHistory, sy), &h.sy, sizeof h.sy);
  std::memcpy(at + offsetof(DiskHistory, eta_n), &h.eta_n, sizeof h.eta_n);
  std::memcpy(at + offsetof(DiskHistory, eta_t), &h.eta_t, sizeof h.eta_t);
  std::memcpy(at + offsetof(DiskHistory, touching), &h.touching, sizeof h.touching);
}

PairHistory get_history(const char* at) {
  PairHistory h;
  std::memcpy(&h.sx, at + offsetof(DiskHistory, sx), sizeof h.sx);
  std::memcpy(&h.sy, at + offsetof(DiskHistory, sy), sizeof h.sy);
  std::memcpy(&h.eta_n, at + offsetof(DiskHistory, eta_n), sizeof h.eta_n);
  std::memcpy(&h.eta_t, at + offsetof(DiskHistory, eta_t), sizeof h.eta_t);
  std::memcpy(&h.touching, at + offsetof(DiskHistory, touching), sizeof h.touching);
  return h;
}

}  // namespace ss
