#pragma once
// A tiny glTF author for the loader's tests: binary data goes into one
// buffer (a data URI, or a file), the rest of the document is written by hand.
#include <sstream>
#include <string>
#include <vector>

#include "render/math.h"

namespace tessera {

// A tiny glTF author: binary data goes into one buffer, accessors and
// buffer views are generated, the rest of the document is written by hand.
class MiniGltf {
 public:
  int positions(const std::vector<vec3>& p) {
    std::vector<float> f;
    vec3 lo(1e30f), hi(-1e30f);
    for (const vec3& v : p) {
      f.insert(f.end(), {v.x, v.y, v.z});
      lo = glm::min(lo, v);
      hi = glm::max(hi, v);
    }
    const int view = addView(f.data(), f.size() * 4);
    std::ostringstream a;
    a << "{\"bufferView\":" << view << ",\"componentType\":5126,\"count\":" << p.size()
      << ",\"type\":\"VEC3\",\"min\":[" << lo.x << "," << lo.y << "," << lo.z << "],\"max\":[" << hi.x << ","
      << hi.y << "," << hi.z << "]}";
    return addAccessor(a.str());
  }
  int vec3s(const std::vector<vec3>& p) {
    std::vector<float> f;
    for (const vec3& v : p) f.insert(f.end(), {v.x, v.y, v.z});
    const int view = addView(f.data(), f.size() * 4);
    return addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5126,\"count\":" +
                       std::to_string(p.size()) + ",\"type\":\"VEC3\"}");
  }
  int indices(const std::vector<uint32_t>& idx) {
    const int view = addView(idx.data(), idx.size() * 4);
    return addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5125,\"count\":" +
                       std::to_string(idx.size()) + ",\"type\":\"SCALAR\"}");
  }
  // An accessor written by hand (e.g. one that lies).
  int addAccessor(const std::string& json) {
    accessors_.push_back(json);
    return int(accessors_.size() - 1);
  }
  int addView(const void* data, size_t bytes) {
    while (bin_.size() % 4) bin_.push_back('\0');
    const size_t offset = bin_.size();
    bin_.append(static_cast<const char*>(data), bytes);
    views_.push_back("{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
                     ",\"byteLength\":" + std::to_string(bytes) + "}");
    return int(views_.size() - 1);
  }
  void addRawView(const std::string& json) { views_.push_back(json); }
  const std::string& bin() const { return bin_; }

  // `body`: the document's other members ("nodes", "meshes", ...) without the
  // outer braces. `uri`: the buffer's uri; empty = a base64 data URI.
  std::string document(const std::string& body, const std::string& uri = "") const {
    std::string s = "{\"asset\":{\"version\":\"2.0\"},\n" + body + ",\n\"accessors\":[";
    for (size_t i = 0; i < accessors_.size(); ++i) s += (i ? "," : "") + accessors_[i];
    s += "],\n\"bufferViews\":[";
    for (size_t i = 0; i < views_.size(); ++i) s += (i ? "," : "") + views_[i];
    s += "],\n\"buffers\":[{\"byteLength\":" + std::to_string(bin_.size()) + ",\"uri\":\"" +
         (uri.empty() ? "data:application/octet-stream;base64," + base64(bin_) : uri) + "\"}]}\n";
    return s;
  }

  static std::string base64(const std::string& in) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
      const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
      out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
    }
    if (i + 1 == in.size()) {
      const uint32_t v = uint32_t(uint8_t(in[i])) << 16;
      out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == in.size()) {
      const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8;
      out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
    }
    return out;
  }

 private:
  std::string bin_;
  std::vector<std::string> accessors_, views_;
};

// One triangle (0,0,0) (1,0,0) (0,1,0), counter-clockwise seen from +Z.
struct OneTriangle {
  MiniGltf g;
  int pos, nrm, idx;
  OneTriangle() {
    pos = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)});
    nrm = g.vec3s({vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1)});
    idx = g.indices({0, 1, 2});
  }
  std::string mesh(const std::string& extraPrimitive = "") const {
    return "\"meshes\":[{\"name\":\"tri\",\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) +
           ",\"NORMAL\":" + std::to_string(nrm) + "},\"indices\":" + std::to_string(idx) + extraPrimitive + "}]}]";
  }
};

}  // namespace tessera
