#include "declared_size.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <sstream>

#include <nlohmann/json.hpp>

#include "files.h"
#include "render/image_magic.h"
#include "service_error.h"

namespace tessera {

namespace {

ServiceError gltfJsonTooLarge(const UploadedFile& main, uint64_t bytes) {
  return unprocessable(main.name + ": its glTF JSON is " + std::to_string(bytes >> 20) + " MiB, more than the " +
                       std::to_string(kMaxGltfJsonBytes >> 20) +
                       " MiB the server reads; put buffers and images in a .glb's binary chunk or in files of their own");
}

uint32_t be32(const std::string& b, size_t at) {
  return (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) | (uint32_t(uint8_t(b[at + 2])) << 8) |
         uint32_t(uint8_t(b[at + 3]));
}
uint32_t le32(const std::string& b, size_t at) {
  return uint32_t(uint8_t(b[at])) | (uint32_t(uint8_t(b[at + 1])) << 8) | (uint32_t(uint8_t(b[at + 2])) << 16) |
         (uint32_t(uint8_t(b[at + 3])) << 24);
}

// Each reader below is handed the bytes of its format (imageFormatByMagic).
uint64_t pngPixels(const std::string& b) {
  if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return 0;
  return uint64_t(be32(b, 16)) * be32(b, 20);
}

uint64_t jpegPixels(const std::string& b) {
  size_t at = 2;
  while (at + 4 <= b.size()) {
    if (uint8_t(b[at]) != 0xFF) return 0;
    const uint8_t marker = uint8_t(b[at + 1]);
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9)) {  // no length
      at += 2;
      continue;
    }
    const size_t length = (size_t(uint8_t(b[at + 2])) << 8) | uint8_t(b[at + 3]);
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (at + 9 > b.size()) return 0;
      const uint64_t h = (uint64_t(uint8_t(b[at + 5])) << 8) | uint8_t(b[at + 6]);
      const uint64_t w = (uint64_t(uint8_t(b[at + 7])) << 8) | uint8_t(b[at + 8]);
      return w * h;
    }
    if (length < 2) return 0;
    at += 2 + length;
  }
  return 0;
}

uint64_t hdrPixels(const std::string& b) {
  size_t at = 0;
  for (int lines = 0; lines < 256; ++lines) {  // header lines, then an empty one, then the size
    const size_t end = b.find('\n', at);
    if (end == std::string::npos) return 0;
    const std::string line = b.substr(at, end - at);
    at = end + 1;
    if (!line.empty()) continue;
    const size_t sizeEnd = b.find('\n', at);
    std::istringstream in(b.substr(at, sizeEnd == std::string::npos ? 64 : std::min<size_t>(sizeEnd - at, 64)));
    std::string a, c;
    uint64_t n1 = 0, n2 = 0;
    if (in >> a >> n1 >> c >> n2) return n1 * n2;
    return 0;
  }
  return 0;
}

uint64_t pfmPixels(const std::string& b) {
  std::istringstream in(b.substr(2, 64));
  uint64_t w = 0, h = 0;
  if (in >> w >> h) return w * h;
  return 0;
}

uint64_t exrPixels(const std::string& b) {
  if (b.size() < 8) return 0;
  size_t at = 8;
  while (at < b.size() && at < (size_t(1) << 20)) {
    const size_t nameEnd = b.find('\0', at);
    if (nameEnd == std::string::npos || nameEnd == at) return 0;  // the header's end, or broken
    const std::string name = b.substr(at, nameEnd - at);
    const size_t typeEnd = b.find('\0', nameEnd + 1);
    if (typeEnd == std::string::npos || typeEnd + 4 > b.size()) return 0;
    const std::string type = b.substr(nameEnd + 1, typeEnd - nameEnd - 1);
    const uint32_t size = le32(b, typeEnd + 1);
    const size_t value = typeEnd + 5;
    if (value + size > b.size()) return 0;
    if (name == "dataWindow" && type == "box2i" && size == 16) {
      const int64_t x0 = int32_t(le32(b, value)), y0 = int32_t(le32(b, value + 4));
      const int64_t x1 = int32_t(le32(b, value + 8)), y1 = int32_t(le32(b, value + 12));
      if (x1 < x0 || y1 < y0) return 0;
      return uint64_t(x1 - x0 + 1) * uint64_t(y1 - y0 + 1);
    }
    at = value + size;
  }
  return 0;
}

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

// The bytes of a data: URI (base64), at most `limit` of them: a header is near the start.
std::string dataUriBytes(const std::string& uri, size_t limit) {
  const size_t comma = uri.find(',');
  if (comma == std::string::npos || uri.compare(comma - 7 < comma ? comma - 7 : 0, 7, ";base64") != 0) return "";
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (size_t i = comma + 1; i < uri.size() && out.size() < limit; ++i) {
    const int v = base64Value(uri[i]);
    if (v < 0) continue;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += char((acc >> bits) & 0xFF);
    }
  }
  return out;
}

std::string percentDecoded(const std::string& uri) {
  std::string name;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit((unsigned char)uri[i + 1]) && std::isxdigit((unsigned char)uri[i + 2])) {
      name += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      name += uri[i];
    }
  }
  return name;
}

const UploadedFile* fileNamed(const std::vector<UploadedFile>& files, const std::string& uri) {
  const std::string name = percentDecoded(uri);
  for (const UploadedFile& f : files)
    if (f.name == name) return &f;
  return nullptr;
}

// Bytes [offset, offset + length) of a file, fewer past its end.
std::string bytesOf(const UploadedFile& file, uint64_t offset, uint64_t length) {
  std::string out;
  if (offset >= file.size) return out;
  readFileRange(file.path, offset, size_t(std::min<uint64_t>(length, file.size - offset)), out);
  return out;
}

void refuseNegative(const nlohmann::json& doc, const char* array, const char* field) {
  if (!doc.contains(array) || !doc[array].is_array()) return;
  const auto& list = doc[array];
  for (size_t i = 0; i < list.size(); ++i) {
    if (!list[i].is_object() || !list[i].contains(field)) continue;
    const auto& v = list[i][field];
    if (v.is_number() && v.get<double>() < 0)
      throw unprocessable(std::string(array) + "[" + std::to_string(i) + "]." + field + " is negative");
  }
}

}  // namespace

uint64_t declaredPixels(const std::string& bytes) {
  switch (imageFormatByMagic(bytes)) {
    case ImageFormat::Png: return pngPixels(bytes);
    case ImageFormat::Jpeg: return jpegPixels(bytes);
    case ImageFormat::Radiance: return hdrPixels(bytes);
    case ImageFormat::Pfm: return pfmPixels(bytes);
    case ImageFormat::OpenExr: return exrPixels(bytes);
    default: return 0;
  }
}

GltfHeader readGltfHeader(const UploadedFile& main) {
  GltfHeader h;
  try {
    const std::string head = bytesOf(main, 0, 20);
    std::string json;
    if (head.size() >= 20 && head.compare(0, 4, "glTF") == 0) {
      h.glb = true;
      const uint64_t jsonLength = le32(head, 12);
      if (le32(head, 16) != 0x4E4F534Au || 20 + jsonLength > main.size) return h;
      if (jsonLength > kMaxGltfJsonBytes) throw gltfJsonTooLarge(main, jsonLength);
      json = bytesOf(main, 20, jsonLength);
      const uint64_t binAt = 20 + ((jsonLength + 3) & ~uint64_t(3));
      const std::string binHead = bytesOf(main, binAt, 8);
      if (binHead.size() == 8 && le32(binHead, 4) == 0x004E4942u) {
        h.binOffset = binAt + 8;
        h.binLength = std::min<uint64_t>(le32(binHead, 0), main.size - binAt - 8);
      }
    } else {
      if (main.size > kMaxGltfJsonBytes) throw gltfJsonTooLarge(main, main.size);
      json = bytesOf(main, 0, main.size);
    }
    h.doc = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception&) {
    return GltfHeader{};  // the validator names the problem
  }
  h.parsed = h.doc.is_object();
  return h;
}

uint64_t scenePixels(const GltfHeader& h, const UploadedFile& main, const std::vector<UploadedFile>& files) {
  constexpr size_t kHeaderBytes = 1 << 20;
  if (!h.parsed) return 0;
  const nlohmann::json& doc = h.doc;
  refuseNegative(doc, "bufferViews", "byteOffset");
  refuseNegative(doc, "bufferViews", "byteLength");
  refuseNegative(doc, "accessors", "byteOffset");
  if (!doc.contains("images") || !doc["images"].is_array()) return 0;

  // At most `length` bytes from `offset` of buffer `index`.
  auto bufferBytes = [&](size_t index, uint64_t offset, uint64_t length, std::string& out) -> bool {
    if (!doc.contains("buffers") || !doc["buffers"].is_array() || index >= doc["buffers"].size()) return false;
    const auto& buffer = doc["buffers"][index];
    if (!buffer.is_object()) return false;
    if (!buffer.contains("uri")) {
      if (!h.glb || index != 0) return false;
      if (offset >= h.binLength) return true;
      out = bytesOf(main, h.binOffset + offset, std::min(length, h.binLength - offset));
      return true;
    }
    if (!buffer["uri"].is_string()) return false;
    const std::string uri = buffer["uri"];
    if (uri.rfind("data:", 0) == 0) {
      const std::string all = dataUriBytes(uri, offset + length);
      if (offset < all.size()) out = all.substr(offset, length);
      return true;
    }
    const UploadedFile* file = fileNamed(files, uri);
    if (!file) return false;
    out = bytesOf(*file, offset, length);
    return true;
  };

  uint64_t total = 0;
  try {
  for (const auto& image : doc["images"]) {
    if (!image.is_object()) continue;
    std::string head;
    if (image.contains("uri") && image["uri"].is_string()) {
      const std::string uri = image["uri"];
      if (uri.rfind("data:", 0) == 0) {
        head = dataUriBytes(uri, kHeaderBytes);
      } else if (const UploadedFile* file = fileNamed(files, uri)) {
        head = bytesOf(*file, 0, kHeaderBytes);
      }
    } else if (image.contains("bufferView") && image["bufferView"].is_number_unsigned() && doc.contains("bufferViews") &&
               doc["bufferViews"].is_array() && image["bufferView"].get<size_t>() < doc["bufferViews"].size()) {
      const auto& view = doc["bufferViews"][image["bufferView"].get<size_t>()];
      if (view.is_object() && view.contains("buffer") && view["buffer"].is_number_unsigned()) {
        const uint64_t offset = view.value("byteOffset", uint64_t(0));
        const uint64_t length = std::min<uint64_t>(view.value("byteLength", uint64_t(0)), kHeaderBytes);
        bufferBytes(view["buffer"].get<size_t>(), offset, length, head);
      }
    }
    const uint64_t n = declaredPixels(head);
    total = total + n < total ? UINT64_MAX : total + n;
  }
  } catch (const nlohmann::json::exception&) {  // a field of the wrong type: the validator says which
  }
  return total;
}

std::vector<std::string> unreferencedFiles(const GltfHeader& h, const UploadedFile& main,
                                           const std::vector<UploadedFile>& files) {
  std::vector<std::string> referenced;
  if (!h.parsed) return {};  // the validator refuses it anyway
  for (const char* array : {"buffers", "images"}) {
    if (!h.doc.contains(array) || !h.doc[array].is_array()) continue;
    for (const auto& item : h.doc[array])
      if (item.is_object() && item.contains("uri") && item["uri"].is_string())
        referenced.push_back(percentDecoded(item["uri"].get<std::string>()));
  }
  std::vector<std::string> unreferenced;
  for (const UploadedFile& f : files)
    if (f.name != main.name && std::find(referenced.begin(), referenced.end(), f.name) == referenced.end())
      unreferenced.push_back(f.name);
  return unreferenced;
}

std::string probeExtension(const std::string& b) {
  switch (imageFormatByMagic(b)) {
    // The two program names Radiance files start with ("#?" alone is any comment).
    case ImageFormat::Radiance: return b.rfind("#?RADIANCE", 0) == 0 || b.rfind("#?RGBE", 0) == 0 ? ".hdr" : "";
    case ImageFormat::OpenExr: return ".exr";
    case ImageFormat::Pfm: return ".pfm";
    default: return "";
  }
}

}  // namespace tessera
