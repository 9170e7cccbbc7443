#pragma once
// Range requests: one byte range (206) or the whole body (200). A list of
// ranges is answered with the whole body: a multipart/byteranges answer to
// "bytes=0-,0-,0-,..." was the body times the number of ranges in memory.
#include <cstddef>
#include <optional>
#include <string>

namespace tessera {

struct ByteRange {
  size_t first = 0, last = 0;  // inclusive
};

enum class RangeKind { Whole, One, Unsatisfiable };

// `header`: the Range header's value ("" if none); `size`: the body's size.
RangeKind parseRange(const std::string& header, size_t size, ByteRange& out);

}  // namespace tessera
