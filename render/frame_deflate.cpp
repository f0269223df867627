#include "render/frame_deflate.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>

namespace ss {

namespace {

// RFC 1951, 3.2.5: lengths 3..258 and distances 1..32768 as a code plus extra bits.
constexpr uint16_t kLenBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                   31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr uint8_t kLenExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr uint16_t kDistBase[30] = {1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
                                    193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
constexpr uint8_t kDistExtra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
// The order in which the code-length code's lengths are sent (3.2.7).
constexpr uint8_t kClOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

constexpr int kMaxMatch = 258, kMinMatch = 3, kHashBits = 15;
constexpr uint32_t kMatchFlag = 0x80000000u;  // token = kMatchFlag | distance << 9 | length; else a literal byte

struct LengthTable {
  std::array<uint8_t, kMaxMatch + 1> code{};  // 0..28, symbol 257 + code
  LengthTable() {
    for (int c = 0; c < 29; ++c) {
      const int hi = c == 28 ? 258 : kLenBase[c] + (1 << kLenExtra[c]) - 1;
      for (int l = kLenBase[c]; l <= hi && l <= kMaxMatch; ++l) code[l] = static_cast<uint8_t>(c);
    }
  }
};
const LengthTable kLenCode;

// Distance 1..32768 -> its code 0..29, by two tables as zlib does.
struct DistTable {
  std::array<uint8_t, 512> code{};  // [d - 1] for d <= 256, [256 + ((d - 1) >> 7)] beyond
  DistTable() {
    for (uint32_t d = 1; d <= 32768; ++d) {
      int c = 29;
      while (kDistBase[c] > d) --c;
      code[d <= 256 ? d - 1 : 256 + ((d - 1) >> 7)] = static_cast<uint8_t>(c);
    }
  }
};
const DistTable kDistCode;
inline int dist_code(uint32_t d) { return kDistCode.code[d <= 256 ? d - 1 : 256 + ((d - 1) >> 7)]; }

uint32_t reverse_bits(uint32_t code, int n) {
  uint32_t r = 0;
  for (int i = 0; i < n; ++i) r |= ((code >> i) & 1u) << (n - 1 - i);
  return r;
}

// Length-limited Huffman code lengths for freq[0, n): a Huffman tree by the two-queue method, its
// depths clamped to max_bits and the Kraft sum repaired by moving leaves down (as miniz does),
// the shortest lengths given to the most frequent symbols. At least two symbols must have a
// non-zero frequency; the code is then complete, as zlib's inflate wants.
void huffman_lengths(const uint32_t* freq, int n, int max_bits, uint8_t* len) {
  std::fill(len, len + n, uint8_t{0});
  std::array<int, 320> sym{};
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (freq[i]) sym[m++] = i;
  if (m < 2) {
    if (m == 1) len[sym[0]] = 1;
    return;
  }
  std::sort(sym.begin(), sym.begin() + m, [&](int a, int b) { return freq[a] != freq[b] ? freq[a] < freq[b] : a < b; });
  // Nodes 0..m-1 are the leaves in sorted order, m..2m-2 the internal nodes in creation order
  // (their weights do not decrease, so the two smallest are always at the fronts of the two queues).
  std::array<uint64_t, 640> w{};
  std::array<int, 640> parent{};
  for (int i = 0; i < m; ++i) w[i] = freq[sym[i]];
  int leaf = 0, inner = m;
  for (int k = m; k < 2 * m - 1; ++k) {
    int pick[2];
    for (int& p : pick) p = (leaf < m && (inner >= k || w[leaf] <= w[inner])) ? leaf++ : inner++;
    w[k] = w[pick[0]] + w[pick[1]];
    parent[pick[0]] = parent[pick[1]] = k;
  }
  std::array<int, 640> depth{};
  std::array<int, 64> count{};
  depth[2 * m - 2] = 0;
  for (int k = 2 * m - 3; k >= 0; --k) depth[k] = depth[parent[k]] + 1;
  for (int i = 0; i < m; ++i) ++count[std::min(depth[i], max_bits)];
  uint64_t kraft = 0;
  for (int b = 1; b <= max_bits; ++b) kraft += static_cast<uint64_t>(count[b]) << (max_bits - b);
  while (kraft > (uint64_t{1} << max_bits)) {  // each pass lowers the sum by exactly one
    --count[max_bits];
    for (int b = max_bits - 1; b > 0; --b)
      if (count[b]) {
        --count[b];
        count[b + 1] += 2;
        break;
      }
    --kraft;
  }
  int i = 0;  // least frequent first, so the longest lengths go to them
  for (int b = max_bits; b >= 1; --b)
    for (int c = 0; c < count[b]; ++c) len[sym[i++]] = static_cast<uint8_t>(b);
}

// Complete codes need two symbols in an alphabet with a non-zero frequency: give the first unused
// of symbols 0 and 1 a count of one (an unused symbol costs nothing but its length in the header).
void ensure_two_symbols(uint32_t* freq, int n) {
  while (std::count_if(freq, freq + n, [](uint32_t f) { return f != 0; }) < 2) ++freq[freq[0] ? 1 : 0];
}

// Canonical codes (3.2.2), bit-reversed because deflate sends Huffman codes from their top bit
// into a stream filled from the low bit.
void canonical_codes(const uint8_t* len, int n, uint32_t* code) {
  std::array<uint32_t, 17> count{}, next{};
  for (int i = 0; i < n; ++i) ++count[len[i]];
  count[0] = 0;
  uint32_t c = 0;
  for (int b = 1; b <= 16; ++b) {
    c = (c + count[b - 1]) << 1;
    next[b] = c;
  }
  for (int i = 0; i < n; ++i) code[i] = len[i] ? reverse_bits(next[len[i]]++, len[i]) : 0;
}

// Bits into a byte buffer, low bit first. put() takes at most 56 bits; the buffer needs 8 bytes
// of slack beyond what is written.
struct BitWriter {
  uint8_t* p;
  uint64_t buf = 0;
  int n = 0;
  void put(uint64_t bits, int k) {
    buf |= bits << n;
    n += k;
    std::memcpy(p, &buf, 8);
    p += n >> 3;
    buf = (n & ~7) == 64 ? 0 : buf >> (n & ~7);
    n &= 7;
  }
  void align() {
    if (n) put(0, 8 - n);
  }
};

inline uint32_t load32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline uint64_t load64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// Length of the common prefix of a and b, at most max.
inline uint32_t match_length(const uint8_t* a, const uint8_t* b, uint32_t max) {
  uint32_t l = 0;
  while (l + 8 <= max) {
    const uint64_t x = load64(a + l) ^ load64(b + l);
    if (x) return l + static_cast<uint32_t>(__builtin_ctzll(x) >> 3);
    l += 8;
  }
  while (l < max && a[l] == b[l]) ++l;
  return l;
}

}  // namespace

void frame_deflate(const uint8_t* raw, size_t n, size_t row_bytes, int bpp, std::vector<uint8_t>& out) {
  const uint32_t back = static_cast<uint32_t>(bpp);
  const uint32_t up = row_bytes <= 32768 ? static_cast<uint32_t>(row_bytes) : 0;  // 0: beyond the window

  const size_t rows_per_block = std::max<size_t>(1, (size_t{256} << 10) / std::max<size_t>(row_bytes, 1));
  const size_t block_bytes = std::max<size_t>(rows_per_block * row_bytes, 1);
  thread_local std::vector<uint32_t> tokens;
  // Only grows, and is not zero-filled: fresh memory costs a page fault per 4 KiB touched here,
  // and the bound below is twice the input while a frame needs about half of it.
  thread_local std::unique_ptr<uint8_t[]> buf;
  thread_local size_t buf_size = 0;
  thread_local std::vector<uint32_t> table;  // hash of 3 bytes -> the last position they were seen at
  if (tokens.size() < std::min(block_bytes, n) + 1) tokens.resize(std::min(block_bytes, n) + 1);
  table.assign(size_t{1} << kHashBits, 0u);
  // Worst case: per block a header of < 700 bytes, and at most 2 bytes per input byte (a
  // literal's code has at most 15 bits, a match of 3 or more bytes at most 48).
  const size_t blocks = (n + block_bytes - 1) / std::max<size_t>(block_bytes, 1);
  const size_t bound = 2 + 4 + 16 + (blocks + 1) * 700 + 2 * n + 16;
  if (buf_size < bound) {
    buf.reset(new uint8_t[bound]);
    buf_size = bound;
  }

  BitWriter bw{buf.get()};
  *bw.p++ = 0x78;  // zlib header: deflate, 32 KiB window; 0x7801 is a multiple of 31
  *bw.p++ = 0x01;

  uint32_t lfreq[286], dfreq[30];
  uint8_t llen[286], dlen[30];
  uint32_t lcode[286], dcode[30];
  size_t pos = 0;
  do {  // one block even for n == 0
    const size_t end = std::min(n, pos + block_bytes);
    std::fill(lfreq, lfreq + 286, 0u);
    std::fill(dfreq, dfreq + 30, 0u);
    size_t nt = 0;
    uint32_t last_d = back;
    for (size_t i = pos; i < end;) {
      const uint32_t max = static_cast<uint32_t>(std::min<size_t>(kMaxMatch, end - i));
      uint32_t best = 0, best_d = 0;
      if (max >= 4) {  // the 4-byte loads below stay inside the block
        const uint8_t* a = raw + i;
        const uint32_t x = load32(a);
        // one pixel back and one row up: 3 bytes are a match worth taking
        if (i >= back && ((x ^ load32(a - back)) & 0x00ffffffu) == 0) {
          best = match_length(a, a - back, max);
          best_d = back;
        }
        if (best < max && up && i >= up && ((x ^ load32(a - up)) & 0x00ffffffu) == 0) {
          const uint32_t l = match_length(a, a - up, max);
          if (l > best) best = l, best_d = up;
        }
        // the distance of the last match (a grain drawn like the one before it)
        if (best < max && last_d != back && last_d != up && i >= last_d &&
            ((x ^ load32(a - last_d)) & 0x00ffffffu) == 0) {
          const uint32_t l = match_length(a, a - last_d, max);
          if (l > best) best = l, best_d = last_d;
        }
        // the last place these 3 bytes were seen (often the grain before, drawn alike)
        uint32_t& slot = table[((x & 0xffffffu) * 2654435761u) >> (32 - kHashBits)];
        const size_t c = slot;
        slot = static_cast<uint32_t>(i);
        if (best < max && c < i && i - c <= 32768 && ((load32(raw + c) ^ x) & 0xffffffu) == 0) {
          const uint32_t l = match_length(a, raw + c, max);
          if (l > best) best = l, best_d = static_cast<uint32_t>(i - c);
        }
      } else if (max >= kMinMatch && i >= back && raw[i] == raw[i - back] && raw[i + 1] == raw[i + 1 - back] &&
                 raw[i + 2] == raw[i + 2 - back]) {
        best = match_length(raw + i, raw + i - back, max);
        best_d = back;
      }
      if (best >= kMinMatch) {
        last_d = best_d;
        tokens[nt++] = kMatchFlag | best_d << 9 | best;
        ++lfreq[257 + kLenCode.code[best]];
        ++dfreq[dist_code(best_d)];
        // the match's last positions go into the table too (the next match often starts there)
        if (best >= 8 && i + best + 2 <= n)
          table[((load32(raw + i + best - 2) & 0xffffffu) * 2654435761u) >> (32 - kHashBits)] = static_cast<uint32_t>(i + best - 2);
        i += best;
      } else {
        // No match here: the rest of this pixel goes out as literals unsearched (a match seldom
        // starts inside a pixel), which divides the searches in textured parts by bpp.
        const size_t stop = std::min(end, i + back);
        for (; i < stop; ++i) {
          tokens[nt++] = raw[i];
          ++lfreq[raw[i]];
        }
      }
    }
    ++lfreq[256];  // end of block
    ensure_two_symbols(lfreq, 286);
    ensure_two_symbols(dfreq, 30);
    huffman_lengths(lfreq, 286, 15, llen);
    huffman_lengths(dfreq, 30, 15, dlen);
    canonical_codes(llen, 286, lcode);
    canonical_codes(dlen, 30, dcode);

    // The block header (3.2.7): both alphabets' lengths as one sequence, run-length coded.
    int hlit = 286, hdist = 30;
    while (hlit > 257 && llen[hlit - 1] == 0) --hlit;
    while (hdist > 1 && dlen[hdist - 1] == 0) --hdist;
    uint8_t seq[316];
    std::memcpy(seq, llen, hlit);
    std::memcpy(seq + hlit, dlen, hdist);
    const int nseq = hlit + hdist;
    uint8_t rle_sym[316], rle_extra[316];
    int nrle = 0;
    uint32_t cfreq[19] = {};
    for (int i = 0; i < nseq;) {
      const uint8_t v = seq[i];
      int run = 1;
      while (i + run < nseq && seq[i + run] == v) ++run;
      i += run;
      auto emit = [&](uint8_t s, uint8_t e) {
        rle_sym[nrle] = s;
        rle_extra[nrle++] = e;
        ++cfreq[s];
      };
      if (v == 0) {
        while (run >= 11) { const int k = std::min(run, 138); emit(18, static_cast<uint8_t>(k - 11)); run -= k; }
        if (run >= 3) { emit(17, static_cast<uint8_t>(run - 3)); run = 0; }
        while (run-- > 0) emit(0, 0);
      } else {
        emit(v, 0);
        --run;
        while (run >= 3) { const int k = std::min(run, 6); emit(16, static_cast<uint8_t>(k - 3)); run -= k; }
        while (run-- > 0) emit(v, 0);
      }
    }
    ensure_two_symbols(cfreq, 19);
    uint8_t clen[19];
    uint32_t ccode[19];
    huffman_lengths(cfreq, 19, 7, clen);
    canonical_codes(clen, 19, ccode);
    int hclen = 19;
    while (hclen > 4 && clen[kClOrder[hclen - 1]] == 0) --hclen;

    const bool final = end == n;
    bw.put((final ? 1u : 0u) | 2u << 1, 3);  // BFINAL, BTYPE = 2 (dynamic Huffman)
    bw.put(static_cast<uint64_t>(hlit - 257) | static_cast<uint64_t>(hdist - 1) << 5 | static_cast<uint64_t>(hclen - 4) << 10, 14);
    for (int i = 0; i < hclen; ++i) bw.put(clen[kClOrder[i]], 3);
    for (int i = 0; i < nrle; ++i) {
      const uint8_t s = rle_sym[i];
      bw.put(ccode[s], clen[s]);
      if (s == 16) bw.put(rle_extra[i], 2);
      else if (s == 17) bw.put(rle_extra[i], 3);
      else if (s == 18) bw.put(rle_extra[i], 7);
    }

    // A match's three parts (length code and extra bits, distance code and extra bits) go out
    // as one put of at most 48 bits.
    for (size_t t = 0; t < nt; ++t) {
      const uint32_t tok = tokens[t];
      if (!(tok & kMatchFlag)) {
        bw.put(lcode[tok], llen[tok]);
        continue;
      }
      const uint32_t l = tok & 0x1ff, d = (tok >> 9) & 0xffff;
      const int c = kLenCode.code[l];
      const int sym = 257 + c;
      uint64_t bits = lcode[sym];
      int k = llen[sym];
      bits |= static_cast<uint64_t>(l - kLenBase[c]) << k;
      k += kLenExtra[c];
      const int dc = dist_code(d);
      bits |= static_cast<uint64_t>(dcode[dc]) << k;
      k += dlen[dc];
      bits |= static_cast<uint64_t>(d - kDistBase[dc]) << k;
      k += kDistExtra[dc];
      bw.put(bits, k);
    }
    bw.put(lcode[256], llen[256]);
    pos = end;
  } while (pos < n);
  bw.align();
  const uint32_t adler = static_cast<uint32_t>(adler32_z(1, raw, n));
  for (int b = 3; b >= 0; --b) *bw.p++ = static_cast<uint8_t>(adler >> (8 * b));
  // Headroom, so that frames a little larger than the last do not reallocate (and fault in)
  // the caller's buffer each time.
  const size_t len = static_cast<size_t>(bw.p - buf.get());
  if (out.capacity() < len) out.reserve(len + len / 4 + 4096);
  out.assign(buf.get(), bw.p);
}

}  // namespace ss
