// The stored form of a contact's history (PairHistory without the rolling spring): the 40-byte
// record that state files (HIST, WALL), checkpoints and a tool's saved pairs share. It lives with
// the laws, next to PairHistory, so that the engine and the tools save their histories without
// depending on a file format (physics/io).
#pragma once

#include <cstdint>

namespace ss {

struct PairHistory;

// A pair history as stored in HIST, WALL and the slider's pairs (PairHistory without the rolling
// spring, which goes in its own section or tail): 40 bytes, padding zeroed.
struct DiskHistory {
  double sx, sy, eta_n, eta_t;
  uint8_t touching;
};
static_assert(sizeof(DiskHistory) == 40, "the stored history record is 40 bytes");
// Field by field into zeroed bytes, so that a file is a function of the state alone.
void put_history(char* at, const PairHistory& h);
PairHistory get_history(const char* at);  // sr = 0: the caller adds the ROLL values

}  // namespace ss
