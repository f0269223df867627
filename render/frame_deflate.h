// A deflate (RFC 1950/1951) encoder made for rendered frames: flat colours with antialiased edges.
//
// General encoders (zlib, libdeflate) search hash chains for the best of many earlier matches.
// On our frames most useful matches are at one of four places: the pixel before (inside a disk,
// the background), the pixel above (vertical edges, the rest of the background), the distance of
// the last match, or the last place the same three bytes were seen (the grain before, drawn
// alike). This encoder tries those four only, takes the longest greedily, searches only at pixel
// starts inside runs of literals, and codes the result with one dynamic Huffman block per 256 KiB
// strip of rows. On our frames it gives zlib level 1's size for about 45 % of its CPU
// (docs/rendering.md, "Speed"). The output is plain zlib: any PNG reader decodes it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ss {

// Appends to out the zlib stream (header, deflate blocks, Adler-32) of raw[0, n): PNG scanlines of
// row_bytes bytes each (filter byte included), bpp bytes per pixel (1..8). n must be a multiple of
// row_bytes. out's memory is reused when it is large enough.
void frame_deflate(const uint8_t* raw, size_t n, size_t row_bytes, int bpp, std::vector<uint8_t>& out);

}  // namespace ss
