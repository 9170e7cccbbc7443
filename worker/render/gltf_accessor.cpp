#include "gltf_accessor.h"

#include <algorithm>
#include <cstring>

#include "errors.h"

namespace tessera {

namespace {

// Accessors, sparse index and value lists alike: `count` elements of
// `components` components each, `stride` bytes apart from `data`.
struct ElementView {
  const unsigned char* data;
  size_t stride, count;
  int componentType, components;
  bool normalized;
};

// The bytes of `count` elements of `elementSize` bytes at `byteOffset`
// inside buffer view `viewIndex`, `stride` apart (the view's byteStride, or
// packed), checked against the view and its buffer.
const unsigned char* viewBytes(const tinygltf::Model& model, int viewIndex, size_t byteOffset, size_t count,
                               size_t elementSize, bool packed, size_t& stride, const std::string& what,
                               const std::string& source) {
  if (viewIndex < 0 || size_t(viewIndex) >= model.bufferViews.size())
    throw InputError(source, what + " has no valid bufferView");
  const tinygltf::BufferView& bv = model.bufferViews[size_t(viewIndex)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    throw InputError(source, what + ": bufferView names a missing buffer");
  const tinygltf::Buffer& buf = model.buffers[size_t(bv.buffer)];
  stride = bv.byteStride && !packed ? bv.byteStride : elementSize;
  if (stride < elementSize) throw InputError(source, what + ": byteStride smaller than the element");
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
    throw InputError(source, what + ": bufferView lies outside its buffer (truncated or missing buffer?)");
  if (count > 0) {
    if (count > (size_t(1) << 31)) throw InputError(source, what + " has too many elements");
    const size_t need = byteOffset + stride * (count - 1) + elementSize;
    if (byteOffset > bv.byteLength || need > bv.byteLength || need < byteOffset)
      throw InputError(source, what + " reads past the end of its bufferView");
  }
  return buf.data.data() + bv.byteOffset + byteOffset;
}

float readComponent(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? *p / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const float v = float(int8_t(*p));
      return normalized ? std::max(v / 127.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return float(v);
    }
    default:
      return 0.0f;
  }
}

uint32_t readIndex(const unsigned char* p, int type, const std::string& what, const std::string& source) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t s;
      std::memcpy(&s, p, 2);
      return s;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default:
      throw InputError(source, what + ": indices must be unsigned integers");
  }
}

const tinygltf::Accessor& accessorAt(const tinygltf::Model& model, int index, const std::string& source) {
  if (index < 0 || size_t(index) >= model.accessors.size())
    throw InputError(source, "accessor " + std::to_string(index) + " does not exist");
  return model.accessors[size_t(index)];
}

int componentSize(int componentType, const std::string& what, const std::string& source) {
  const int size = tinygltf::GetComponentSizeInBytes(uint32_t(componentType));
  if (size <= 0) throw InputError(source, what + " has an unknown component type");
  return size;
}

// Calls put(element, view, at) for every element the accessor defines, base
// values first, then the sparse substitutions; `at` null means "zero" (a
// sparse accessor without a bufferView).
// A sparse accessor without a bufferView is zeros wherever its list does not
// say otherwise: its size is not bounded by any bytes in the file, so by this.
constexpr size_t kMaxZeroBasedElements = size_t(1) << 26;

// Every element the accessor defines, checked before anything is allocated.
struct CheckedAccessor {
  ElementView base;     // data null: zeros (a sparse accessor without a bufferView)
  ElementView indices;  // sparse only (count 0 otherwise)
  ElementView values;
  int indexType = 0;
};

CheckedAccessor checkAccessor(const tinygltf::Model& model, int index, int components, const std::string& source) {
  const std::string what = "accessor " + std::to_string(index);
  const tinygltf::Accessor& a = accessorAt(model, index, source);
  if (tinygltf::GetNumComponentsInType(uint32_t(a.type)) != components)
    throw InputError(source, what + " has an unexpected type");
  const size_t size = size_t(componentSize(a.componentType, what, source));
  const size_t elementSize = size * size_t(components);
  CheckedAccessor c;
  c.base = {nullptr, elementSize, a.count, a.componentType, components, a.normalized};
  c.indices = c.values = {nullptr, 0, 0, a.componentType, components, a.normalized};
  if (a.count > (size_t(1) << 31)) throw InputError(source, what + " has too many elements");
  if (a.bufferView >= 0 || !a.sparse.isSparse) {
    c.base.data = viewBytes(model, a.bufferView, a.byteOffset, a.count, elementSize, false, c.base.stride, what, source);
  } else if (a.count > kMaxZeroBasedElements) {
    throw InputError(source, what + " is sparse without a bufferView and has " + std::to_string(a.count) +
                                 " elements; at most " + std::to_string(kMaxZeroBasedElements) + " are read");
  }
  if (!a.sparse.isSparse) return c;
  const auto& sp = a.sparse;
  if (sp.count < 1 || size_t(sp.count) > a.count)
    throw InputError(source, what + ": sparse count " + std::to_string(sp.count) + " must be 1 to the accessor's count");
  const size_t n = size_t(sp.count);
  // Sparse index and value lists are tightly packed (the spec forbids byteStride on their views).
  const size_t indexSize = size_t(componentSize(sp.indices.componentType, what + " sparse indices", source));
  c.indexType = sp.indices.componentType;
  c.indices.count = c.values.count = n;
  c.indices.data = viewBytes(model, sp.indices.bufferView, size_t(sp.indices.byteOffset), n, indexSize, true,
                             c.indices.stride, what + " sparse indices", source);
  c.values.data = viewBytes(model, sp.values.bufferView, size_t(sp.values.byteOffset), n, elementSize, true,
                            c.values.stride, what + " sparse values", source);
  return c;
}

// Calls put(element, view, at) for every element, base values first, then
// the sparse substitutions; `at` null means zero.
template <typename Put>
void forEachElement(const tinygltf::Model& model, int index, const CheckedAccessor& c, const std::string& source, Put put) {
  const ElementView& base = c.base;
  for (size_t i = 0; i < base.count; ++i) put(i, base, base.data ? base.data + i * base.stride : nullptr);
  const std::string indicesWhat = "accessor " + std::to_string(index) + " sparse indices";
  uint32_t previous = 0;
  const size_t n = c.indices.count;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = readIndex(c.indices.data + k * c.indices.stride, c.indexType, indicesWhat, source);
    if (i >= base.count)
      throw InputError(source, indicesWhat + ": index " + std::to_string(i) + " is past the accessor's " +
                                   std::to_string(base.count) + " elements");
    if (k > 0 && i <= previous) throw InputError(source, indicesWhat + " must increase strictly");
    previous = i;
    put(size_t(i), c.values, c.values.data + k * c.values.stride);
  }
}

template <int N>
std::vector<glm::vec<N, float>> readFloats(const tinygltf::Model& model, int index, const std::string& source) {
  const CheckedAccessor c = checkAccessor(model, index, N, source);
  std::vector<glm::vec<N, float>> out(c.base.count);
  forEachElement(model, index, c, source, [&](size_t i, const ElementView& v, const unsigned char* at) {
    const size_t size = size_t(tinygltf::GetComponentSizeInBytes(uint32_t(v.componentType)));
    for (int k = 0; k < N; ++k) out[i][k] = at ? readComponent(at + size_t(k) * size, v.componentType, v.normalized) : 0.0f;
  });
  return out;
}

}  // namespace

std::vector<vec3> readVec3Accessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  return readFloats<3>(model, accessor, source);
}

std::vector<vec2> readVec2Accessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  return readFloats<2>(model, accessor, source);
}

std::vector<vec4> readVec4Accessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  return readFloats<4>(model, accessor, source);
}

std::vector<vec4> readColorAccessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  const tinygltf::Accessor& a = accessorAt(model, accessor, source);
  if (a.type == TINYGLTF_TYPE_VEC4) return readVec4Accessor(model, accessor, source);
  std::vector<vec4> out;
  for (const vec3& c : readVec3Accessor(model, accessor, source)) out.emplace_back(c, 1.0f);
  return out;
}

std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  const std::string what = "accessor " + std::to_string(accessor);
  const CheckedAccessor c = checkAccessor(model, accessor, 1, source);
  std::vector<uint32_t> out(c.base.count);
  forEachElement(model, accessor, c, source, [&](size_t i, const ElementView& v, const unsigned char* at) {
    out[i] = at ? readIndex(at, v.componentType, what, source) : 0;
  });
  return out;
}

}  // namespace tessera
