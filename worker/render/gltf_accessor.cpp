#include "gltf_accessor.h"

#include <cstring>

#include "errors.h"

namespace tessera {

namespace {

struct AccessorView {
  const unsigned char* data;
  size_t stride, count;
  int componentType, components;
  bool normalized;
};

AccessorView viewOf(const tinygltf::Model& model, int index, int wantComponents, const std::string& source) {
  const std::string what = "accessor " + std::to_string(index);
  if (index < 0 || size_t(index) >= model.accessors.size()) throw InputError(source, what + " does not exist");
  const tinygltf::Accessor& a = model.accessors[size_t(index)];
  if (a.sparse.isSparse) throw InputError(source, what + " is sparse, which is not supported");
  const int components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
  const int componentSize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
  if (components != wantComponents || componentSize <= 0)
    throw InputError(source, what + " has an unexpected type");
  if (a.bufferView < 0 || size_t(a.bufferView) >= model.bufferViews.size())
    throw InputError(source, what + " has no valid bufferView");
  const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    throw InputError(source, what + ": bufferView names a missing buffer");
  const tinygltf::Buffer& buf = model.buffers[size_t(bv.buffer)];
  const size_t elementSize = size_t(components) * size_t(componentSize);
  const size_t stride = bv.byteStride ? bv.byteStride : elementSize;
  if (stride < elementSize) throw InputError(source, what + ": byteStride smaller than the element");
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
    throw InputError(source, what + ": bufferView lies outside its buffer (truncated or missing buffer?)");
  if (a.count > 0) {
    const size_t need = a.byteOffset + stride * (a.count - 1) + elementSize;
    if (a.count > (size_t(1) << 31) || need > bv.byteLength || need < a.byteOffset)
      throw InputError(source, what + " reads past the end of its bufferView");
  }
  return {buf.data.data() + bv.byteOffset + a.byteOffset, stride, a.count, a.componentType, components,
          a.normalized};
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

template <int N>
std::vector<glm::vec<N, float>> readFloats(const tinygltf::Model& model, int index, const std::string& source) {
  const AccessorView v = viewOf(model, index, N, source);
  const int size = tinygltf::GetComponentSizeInBytes(uint32_t(v.componentType));
  std::vector<glm::vec<N, float>> out(v.count);
  for (size_t i = 0; i < v.count; ++i)
    for (int k = 0; k < N; ++k) out[i][k] = readComponent(v.data + i * v.stride + size_t(k * size), v.componentType, v.normalized);
  return out;
}

}  // namespace

std::vector<vec3> readVec3Accessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  return readFloats<3>(model, accessor, source);
}

std::vector<vec2> readVec2Accessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  return readFloats<2>(model, accessor, source);
}

std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int accessor, const std::string& source) {
  const AccessorView v = viewOf(model, accessor, 1, source);
  std::vector<uint32_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    const unsigned char* p = v.data + i * v.stride;
    switch (v.componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        out[i] = *p;
        break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t s;
        std::memcpy(&s, p, 2);
        out[i] = s;
        break;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        std::memcpy(&out[i], p, 4);
        break;
      default:
        throw InputError(source, "accessor " + std::to_string(accessor) + ": indices must be unsigned integers");
    }
  }
  return out;
}

}  // namespace tessera
