#include "gltf_loader.h"

#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "errors.h"
#include "gltf_accessor.h"
#include "gltf_material.h"
#include "image_io.h"
#include "tangent_frames.h"

namespace tessera {

namespace fs = std::filesystem;

namespace {

// ---- File access: no shell expansion (tinygltf's default uses wordexp), and
// ---- with the sandbox on, nothing outside the glTF's own folder.
struct FileAccess {
  std::string baseDir;  // canonical; empty = no external files at all
  bool sandbox;
  size_t maxBytes;
};

// With the sandbox on, why `path` may not be read (empty: it may). tinygltf
// asks for baseDir + "/" + uri first, then for "./" + uri (the working
// directory), which the sandbox never allows.
std::string sandboxProblem(const FileAccess& access, const std::string& path) {
  if (!access.sandbox) return {};
  if (access.baseDir.empty()) return "external file '" + path + "' not allowed here";
  const std::string prefix = access.baseDir.back() == '/' ? access.baseDir : access.baseDir + "/";
  if (path.compare(0, prefix.size(), prefix) != 0) return "external file '" + path + "' lies outside the scene's folder";
  const std::string uri = path.substr(prefix.size());
  if (!uri.empty() && uri[0] == '/')
    return "external file '" + uri + "' is an absolute path, not allowed: files must lie inside the scene's folder";
  const size_t colon = uri.find(':');
  if (colon != std::string::npos && colon > 0 && std::isalpha((unsigned char)uri[0]) &&
      std::all_of(uri.begin(), uri.begin() + long(colon),
                  [](char c) { return std::isalnum((unsigned char)c) || c == '+' || c == '-' || c == '.'; }))
    return "external file '" + uri + "': URI scheme '" + uri.substr(0, colon) +
           ":' not allowed, only relative paths inside the scene's folder";
  std::error_code ec;
  const std::string c = fs::weakly_canonical(fs::path(path), ec).string();
  if (ec || c.compare(0, prefix.size(), prefix) != 0)
    return "external file '" + uri + "' lies outside the scene's folder";
  return {};
}

bool fileExists(const std::string& path, void* user) {
  const auto& access = *static_cast<const FileAccess*>(user);
  std::error_code ec;
  if (access.sandbox) {
    if (access.baseDir.empty()) return true;  // readWholeFile says why not
    const std::string prefix = access.baseDir.back() == '/' ? access.baseDir : access.baseDir + "/";
    if (path.compare(0, prefix.size(), prefix) != 0) return false;  // the working-directory candidate
    if (!sandboxProblem(access, path).empty()) return true;        // readWholeFile says why not
  }
  return fs::is_regular_file(path, ec);
}

std::string expandPath(const std::string& path, void*) { return path; }

bool readWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  const auto& access = *static_cast<const FileAccess*>(user);
  const std::string problem = sandboxProblem(access, path);
  if (!problem.empty()) {
    if (err) *err = problem;
    return false;
  }
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) {
    if (err) *err = "cannot read '" + path + "'";
    return false;
  }
  if (size > access.maxBytes) {
    if (err) *err = "'" + path + "' is larger than the limit";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  out->resize(size_t(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
    if (err) *err = "cannot read '" + path + "'";
    return false;
  }
  return true;
}

bool writeWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is not supported";
  return false;
}

// Keep image bytes as they are; OpenImageIO decodes the ones a material uses.
bool keepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

std::string imageNameHint(const std::vector<unsigned char>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image.png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8) return "image.jpg";
  return "image.unknown";
}

const std::set<std::string> kSupportedExtensions = {"KHR_lights_punctual", "KHR_materials_emissive_strength",
                                                    "KHR_texture_transform", "EXT_mesh_gpu_instancing",
                                                    "KHR_materials_transmission", "KHR_materials_ior",
                                                    "KHR_materials_volume"};

// What a material asks of a texture (glTF's textureInfo and normalTextureInfo alike).
struct TextureUse {
  int index, texCoord;
  const tinygltf::ExtensionMap& extensions;
};

// How a texture's texels are read: sRGB colour (alpha kept for MASK and
// BLEND materials), or linear data (metallic-roughness, normals).
enum class TexelEncoding { Srgb, SrgbWithAlpha, Linear };

// ---- Model -> scene.
class Converter {
 public:
  // `loaderWarnings`: what tinygltf reported (e.g. why an image could not be read).
  Converter(const tinygltf::Model& model, const std::string& source, SceneBuilder& builder,
            const GltfLoadOptions& options, const std::string& loaderWarnings = "")
      : model_(model), source_(source), builder_(builder), options_(options), loaderWarnings_(loaderWarnings) {}

  void run() {
    for (const std::string& ext : model_.extensionsRequired)
      if (!kSupportedExtensions.count(ext)) {
        // A material extension only changes how a surface looks; the core
        // material stays (e.g. the archived KHR_materials_pbrSpecularGlossiness).
        if (ext.rfind("KHR_materials_", 0) == 0) {
          warn("requires extension " + ext + ", which is not supported; materials fall back to pbrMetallicRoughness");
          continue;
        }
        throw InputError(source_, "requires extension " + ext + ", which is not supported");
      }
    for (const std::string& ext : model_.extensionsUsed)
      if (!kSupportedExtensions.count(ext)) warn("extension " + ext + " is not supported; its data is ignored");
    if (!model_.animations.empty()) warn("animations are ignored (the scene is rendered at rest)");
    if (!model_.skins.empty()) warn("skins are ignored (the scene is rendered at rest)");

    materialIds_.assign(model_.materials.size(), UINT32_MAX);
    std::vector<int> roots;
    if (!model_.scenes.empty()) {
      const bool given = model_.defaultScene != -1;  // tinygltf's "no 'scene' field"
      const bool exists = model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size();
      if (given && !exists)
        warn("the default scene " + std::to_string(model_.defaultScene) + " does not exist; scene 0 is rendered");
      const int s = exists ? model_.defaultScene : 0;
      roots = model_.scenes[size_t(s)].nodes;
    } else {
      std::vector<bool> isChild(model_.nodes.size(), false);
      for (const auto& n : model_.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < isChild.size()) isChild[size_t(c)] = true;
      for (size_t i = 0; i < model_.nodes.size(); ++i)
        if (!isChild[i]) roots.push_back(int(i));
    }
    const Expansion expanded = instancedSize(roots);
    if (expanded.triangles > kMaxTriangles)
      throw InputError(source_, "the scene expands to " + std::to_string(expanded.triangles) +
                                    " triangles through its nodes' mesh instances; at most " +
                                    std::to_string(kMaxTriangles) + " are rendered");
    if (expanded.vertices > kMaxVertices)
      throw InputError(source_, "the scene expands to " + std::to_string(expanded.vertices) +
                                    " vertices through its nodes' mesh instances; at most " +
                                    std::to_string(kMaxVertices) + " are read");
    for (int r : roots) visit(r, mat4(1.0f), 0);
    if (builder_.scene().triangles.empty() && builder_.scene().punctualLights.empty())
      warn("the scene has no triangles and no lights");
  }

 private:
  void warn(const std::string& w) { builder_.warn(w); }

  // Each triangle costs some 160 bytes in the scene and Embree's BVH: a small
  // file that instances a big mesh many times could ask for terabytes, so the
  // count (from the accessors' declared sizes, before any data is read) is
  // checked first.
  static constexpr uint64_t kMaxTriangles = uint64_t(1) << 26;
  // Every mesh instance copies all of its primitives' vertices, used or not:
  // counted too, or a few indices over a huge zero-based sparse POSITION
  // accessor, instanced many times, would pass the triangle limit.
  static constexpr uint64_t kMaxVertices = uint64_t(1) << 27;

  // a * b + c, saturating at 2^63: hostile counts must not wrap below the limits.
  static uint64_t mulAdd(uint64_t a, uint64_t b, uint64_t c) {
    constexpr uint64_t kCap = uint64_t(1) << 63;
    if (a != 0 && b > kCap / a) return kCap;
    return std::min(kCap, a * b + std::min(c, kCap));
  }

  struct Expansion {
    uint64_t triangles = 0, vertices = 0;
  };

  Expansion instancedSize(const std::vector<int>& roots) {
    std::vector<uint64_t> perMesh(model_.meshes.size(), 0);
    meshVertices_.assign(model_.meshes.size(), 0);
    for (size_t m = 0; m < model_.meshes.size(); ++m)
      for (const tinygltf::Primitive& prim : model_.meshes[m].primitives) {
        int accessor = prim.indices;
        if (accessor < 0) {
          auto pos = prim.attributes.find("POSITION");
          accessor = pos == prim.attributes.end() ? -1 : pos->second;
        }
        const bool triangles = prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
                               prim.mode == TINYGLTF_MODE_TRIANGLE_FAN || prim.mode == -1;
        if (!triangles || accessor < 0 || size_t(accessor) >= model_.accessors.size()) continue;
        const uint64_t count = uint64_t(model_.accessors[size_t(accessor)].count);
        const bool list = prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == -1;
        perMesh[m] = mulAdd(1, list ? count / 3 : count, perMesh[m]);  // strips and fans: one per index past the second
        auto pos = prim.attributes.find("POSITION");
        if (pos != prim.attributes.end() && pos->second >= 0 && size_t(pos->second) < model_.accessors.size())
          meshVertices_[m] = mulAdd(1, uint64_t(model_.accessors[size_t(pos->second)].count), meshVertices_[m]);
      }
    Expansion total;
    std::vector<bool> seen(model_.nodes.size(), false);
    std::vector<int> stack(roots.begin(), roots.end());
    while (!stack.empty()) {  // each node once: cycles and shared children are the visit's errors to report
      const int n = stack.back();
      stack.pop_back();
      if (n < 0 || size_t(n) >= model_.nodes.size() || seen[size_t(n)]) continue;
      seen[size_t(n)] = true;
      const tinygltf::Node& node = model_.nodes[size_t(n)];
      if (node.mesh >= 0 && size_t(node.mesh) < perMesh.size()) {
        total.triangles = mulAdd(perMesh[size_t(node.mesh)], instanceCount(node), total.triangles);
        total.vertices = mulAdd(meshVertices_[size_t(node.mesh)], instanceCount(node), total.vertices);
      }
      stack.insert(stack.end(), node.children.begin(), node.children.end());
    }
    return total;
  }

  // EXT_mesh_gpu_instancing: the node's mesh is drawn once per instance,
  // at node transform x instance transform. The count is the accessors'
  // declared one (checked against the triangle limit before anything is read).
  static const tinygltf::Value* instancingAttributes(const tinygltf::Node& node) {
    auto ext = node.extensions.find("EXT_mesh_gpu_instancing");
    if (ext == node.extensions.end() || !ext->second.Has("attributes")) return nullptr;
    const tinygltf::Value& a = ext->second.Get("attributes");
    return a.IsObject() ? &a : nullptr;
  }

  uint64_t instanceCount(const tinygltf::Node& node) const {
    const tinygltf::Value* a = instancingAttributes(node);
    if (!a) return 1;
    uint64_t count = 0;
    bool any = false;
    for (const char* name : {"TRANSLATION", "ROTATION", "SCALE"})
      if (a->Has(name) && a->Get(name).IsNumber()) {
        const int acc = a->Get(name).GetNumberAsInt();
        const uint64_t c = acc >= 0 && size_t(acc) < model_.accessors.size() ? model_.accessors[size_t(acc)].count : 0;
        count = any ? std::min(count, c) : c;
        any = true;
      }
    return any ? count : 1;
  }

  // The instances' translations, rotations and scales as the file gives them
  // (empty: that part is the identity); the matrices are made one at a time.
  struct Instancing {
    std::vector<vec4> t, r, s;
    size_t count = 1;
    mat4 transform(size_t i) const {
      mat4 tm(1.0f), rm(1.0f), sm(1.0f);
      if (!t.empty()) tm[3] = vec4(vec3(t[i]), 1.0f);
      if (!r.empty()) {
        const glm::quat q(r[i].w, r[i].x, r[i].y, r[i].z);
        const float len = glm::length(q);
        if (len > 0.0f && std::isfinite(len)) rm = glm::mat4_cast(q / len);
      }
      if (!s.empty()) sm = glm::scale(mat4(1.0f), vec3(s[i]));
      return tm * rm * sm;
    }
  };

  Instancing instancing(const tinygltf::Node& node, const std::string& who) {
    Instancing in;
    const tinygltf::Value* a = instancingAttributes(node);
    if (!a) return in;
    auto read = [&](const char* name, int components) -> std::vector<vec4> {
      if (!a->Has(name) || !a->Get(name).IsNumber()) return {};
      const int acc = a->Get(name).GetNumberAsInt();
      if (components == 4) return readVec4Accessor(model_, acc, source_);
      std::vector<vec4> out;
      for (const vec3& v : readVec3Accessor(model_, acc, source_)) out.emplace_back(v, 0.0f);
      return out;
    };
    in.count = size_t(instanceCount(node));
    in.t = read("TRANSLATION", 3);
    in.r = read("ROTATION", 4);
    in.s = read("SCALE", 3);
    if ((!in.t.empty() && in.t.size() != in.count) || (!in.r.empty() && in.r.size() != in.count) ||
        (!in.s.empty() && in.s.size() != in.count))
      warn(who + ": EXT_mesh_gpu_instancing attributes differ in count; " + std::to_string(in.count) + " instances are drawn");
    return in;
  }

  mat4 localTransform(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) {
      mat4 m;
      for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = float(n.matrix[size_t(i)]);  // column-major, as glTF
      return m;
    }
    mat4 t(1.0f), r(1.0f), s(1.0f);
    if (n.translation.size() == 3)
      t[3] = vec4(float(n.translation[0]), float(n.translation[1]), float(n.translation[2]), 1.0f);
    if (n.rotation.size() == 4) {
      const glm::quat q(float(n.rotation[3]), float(n.rotation[0]), float(n.rotation[1]), float(n.rotation[2]));
      const float len = glm::length(q);
      if (!(len > 0.0f) || !std::isfinite(len))
        warn("node '" + n.name + "': its rotation quaternion has no direction (zero or non-finite); no rotation is used");
      r = glm::mat4_cast(glm::normalize(q));
    }
    if (n.scale.size() == 3) {
      s[0][0] = float(n.scale[0]);
      s[1][1] = float(n.scale[1]);
      s[2][2] = float(n.scale[2]);
    }
    return t * r * s;
  }

  void visit(int index, const mat4& parent, int depth) {
    if (index < 0 || size_t(index) >= model_.nodes.size()) throw InputError(source_, "node " + std::to_string(index) + " does not exist");
    if (!onPath_.insert(index).second)
      throw InputError(source_, "the node hierarchy has a cycle at node " + std::to_string(index));
    if (depth > 128) throw InputError(source_, "the node hierarchy is more than 128 levels deep");
    // glTF nodes form disjoint trees: a node reached twice (two parents, or a
    // root that is also a child) would be instanced again at every level, which
    // a hostile file can make exponential.
    if (!visited_.insert(index).second)
      throw InputError(source_, "node " + std::to_string(index) + " has more than one parent (glTF nodes must form trees)");
    const tinygltf::Node& node = model_.nodes[size_t(index)];
    const mat4 world = parent * localTransform(node);
    if (node.mesh >= 0) {
      // A mesh with no triangle vertices draws nothing, however often it is
      // instanced: once, for its errors and warnings, without reading the instances.
      const bool empty = size_t(node.mesh) < meshVertices_.size() && meshVertices_[size_t(node.mesh)] == 0;
      const Instancing in = empty ? Instancing{} : instancing(node, node.name.empty() ? "node " + std::to_string(index) : "node '" + node.name + "'");
      for (size_t i = 0; i < in.count; ++i) addMesh(node.mesh, world * in.transform(i));
    }
    if (node.camera >= 0) addCamera(node.camera, world);
    auto light = node.extensions.find("KHR_lights_punctual");
    if (light != node.extensions.end() && light->second.Has("light")) addLight(light->second.Get("light").GetNumberAsInt(), world);
    for (int c : node.children) visit(c, world, depth + 1);
    onPath_.erase(index);
  }

  void addCamera(int index, const mat4& world) {
    ++builder_.scene().cameraCount;
    if (builder_.scene().camera) return;  // the first camera in traversal order wins
    if (size_t(index) >= model_.cameras.size()) throw InputError(source_, "camera " + std::to_string(index) + " does not exist");
    const tinygltf::Camera& cam = model_.cameras[size_t(index)];
    if (cam.type != "perspective") {
      warn("camera '" + cam.name + "' is " + cam.type + "; only perspective cameras are supported, it is skipped");
      return;
    }
    float yfov = float(cam.perspective.yfov);
    if (!(yfov > 0.0f && yfov < kPi)) {
      warn("camera '" + cam.name + "' has an invalid yfov; using 0.8 rad");
      yfov = 0.8f;
    }
    const Camera camera = Camera::fromMatrix(world, yfov);
    if (!camera.isUsable()) {
      warn("camera '" + cam.name + "' has a degenerate or non-finite transform, or lies beyond +-1e15; it is skipped");
      return;
    }
    builder_.setCamera(camera);
  }

  void addLight(int index, const mat4& world) {
    if (index < 0 || size_t(index) >= model_.lights.size()) throw InputError(source_, "light " + std::to_string(index) + " does not exist");
    const tinygltf::Light& l = model_.lights[size_t(index)];
    PunctualLight p;
    p.name = l.name;
    Color color(1.0f);
    if (l.color.size() >= 3) color = Color(float(l.color[0]), float(l.color[1]), float(l.color[2]));
    // Photometric (candela, lux) to radiometric at 683 lm/W unless the file is in watts (gltf_loader.h).
    // (In double: a file written as watts x 683 reads back the watts exactly.)
    const double scale = options_.lightUnits == LightUnits::Photometric ? 1.0 / double(kLumensPerWatt) : 1.0;
    p.intensity = color * float(l.intensity * scale);
    if (!isFinite(p.intensity) || p.intensity.r < 0 || p.intensity.g < 0 || p.intensity.b < 0) {
      warn("light '" + l.name + "' has a negative or non-finite intensity; it is skipped");
      return;
    }
    p.position = vec3(world[3]);
    const vec3 dir = mat3(world) * vec3(0, 0, -1);
    p.direction = glm::length(dir) > 0.0f ? glm::normalize(dir) : vec3(0, 0, -1);
    if (l.type == "point") {
      p.type = PunctualType::Point;
    } else if (l.type == "spot") {
      p.type = PunctualType::Spot;
      // KHR_lights_punctual: 0 <= inner < outer <= pi/2. A wider cone is
      // clamped to the hemisphere (SceneBuilder keeps every spot within it).
      const double outer = l.spot.outerConeAngle, inner = l.spot.innerConeAngle;
      if (!(outer >= 0.0 && outer <= 0.5 * kPi + 1e-6 && inner >= 0.0 && inner <= outer))
        warn("spot light '" + l.name + "' has cone angles outside 0 <= inner <= outer <= pi/2; they are clamped");
      p.cosInner = std::cos(float(inner));
      p.cosOuter = std::cos(float(outer));
    } else if (l.type == "directional") {
      p.type = PunctualType::Directional;
    } else {
      warn("light '" + l.name + "' has unknown type '" + l.type + "'; it is skipped");
      return;
    }
    if (p.type != PunctualType::Directional && !isUsableCoordinate(p.position)) {
      warn("light '" + l.name + "' is at a non-finite position or beyond +-1e15; it is skipped");
      return;
    }
    if (l.range > 0.0) warn("light '" + l.name + "': range is ignored (inverse-square falloff everywhere)");
    builder_.addPunctualLight(p);
  }

  TextureRef textureFor(const TextureUse& info, TexelEncoding encoding, const std::string& who) {
    TextureRef ref;
    if (info.index < 0) return ref;
    ref.texCoord = info.texCoord;
    readTextureTransform(info.extensions, ref, who);
    if (ref.texCoord != 0 && ref.texCoord != 1) {
      warn(who + " uses TEXCOORD_" + std::to_string(ref.texCoord) + "; only TEXCOORD_0 and _1 are read, TEXCOORD_0 is used instead");
      ref.texCoord = 0;
    }
    ref.index = textureIndex(info.index, encoding, who);
    return ref;
  }

  // KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv, as the extension's GLSL writes it.
  void readTextureTransform(const tinygltf::ExtensionMap& extensions, TextureRef& ref, const std::string& who) {
    auto ext = extensions.find("KHR_texture_transform");
    if (ext == extensions.end()) return;
    const tinygltf::Value& v = ext->second;
    auto pair = [&](const char* name, vec2 fallback) {
      if (!v.Has(name)) return fallback;
      const tinygltf::Value& a = v.Get(name);
      if (!a.IsArray() || a.ArrayLen() != 2 || !a.Get(0).IsNumber() || !a.Get(1).IsNumber()) {
        warn(who + ": KHR_texture_transform " + name + " is not two numbers; ignored");
        return fallback;
      }
      return vec2(float(a.Get(0).GetNumberAsDouble()), float(a.Get(1).GetNumberAsDouble()));
    };
    const vec2 offset = pair("offset", vec2(0.0f)), scale = pair("scale", vec2(1.0f));
    const float rotation = v.Has("rotation") && v.Get("rotation").IsNumber() ? float(v.Get("rotation").GetNumberAsDouble()) : 0.0f;
    if (v.Has("texCoord") && v.Get("texCoord").IsNumber()) ref.texCoord = v.Get("texCoord").GetNumberAsInt();
    if (!std::isfinite(offset.x + offset.y + scale.x + scale.y + rotation)) {
      warn(who + ": KHR_texture_transform has non-finite numbers; ignored");
      return;
    }
    const float c = std::cos(rotation), s = std::sin(rotation);
    // Columns of R S with R = [c s; -s c]: "counter-clockwise" as the image
    // is seen, v running down it. (Khronos' TextureTransformTest marks this
    // direction correct; the other is its red "opposite direction" marker.)
    ref.column0 = vec2(c, -s) * scale.x;
    ref.column1 = vec2(s, c) * scale.y;
    ref.offset = offset;
    ref.transformed = true;
  }

  int textureIndex(int textureId, TexelEncoding encoding, const std::string& who) {
    if (size_t(textureId) >= model_.textures.size()) throw InputError(source_, who + " names a missing texture");
    const auto key = std::make_pair(textureId, encoding);
    auto cached = textureIds_.find(key);
    if (cached != textureIds_.end()) return cached->second;
    const tinygltf::Texture& tex = model_.textures[size_t(textureId)];
    if (tex.source < 0 || size_t(tex.source) >= model_.images.size()) {
      warn(who + ": texture has no image; ignored");
      return textureIds_[key] = -1;
    }
    const tinygltf::Image& img = model_.images[size_t(tex.source)];
    const std::string what = source_ + " (image " + std::to_string(tex.source) + (img.uri.empty() || img.uri.rfind("data:", 0) == 0 ? "" : " '" + img.uri + "'") + ")";
    if (img.image.empty()) {
      // Say why, if tinygltf did (a missing file, or one outside the scene's folder).
      std::string why;
      std::istringstream lines(loaderWarnings_);
      for (std::string line; why.empty() && std::getline(lines, line);)
        if (!img.uri.empty() && line.find(img.uri) != std::string::npos && line.rfind("Failed to load", 0) != 0) why = line;
      throw InputError(what, "image data is missing" + (why.empty() ? std::string() : " (" + why + ")"));
    }
    const FloatImage decoded = readImageMemory(img.image, imageNameHint(img.image), what);
    TextureSampler sampler;
    if (tex.sampler >= 0 && size_t(tex.sampler) < model_.samplers.size()) {
      const tinygltf::Sampler& s = model_.samplers[size_t(tex.sampler)];
      auto wrap = [](int w) {
        return w == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE ? Wrap::ClampToEdge
               : w == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? Wrap::MirroredRepeat : Wrap::Repeat;
      };
      sampler.wrapS = wrap(s.wrapS);
      sampler.wrapT = wrap(s.wrapT);
      sampler.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
    }
    // 8-bit colour images are sRGB-encoded; float images are linear already.
    const bool decodeSrgb = encoding != TexelEncoding::Linear && isEightBitFormat(imageNameHint(img.image));
    return textureIds_[key] =
               builder_.addTexture(Texture(decoded, decodeSrgb, sampler, encoding == TexelEncoding::SrgbWithAlpha));
  }

  uint32_t materialFor(int index) {
    if (index < 0) {
      if (defaultMaterial_ == UINT32_MAX) {
        // glTF's default material: base colour 1, metallic 1, roughness 1.
        Material m = phongFromMetallicRoughness(PbrParameters{});
        m.name = "default";
        defaultMaterial_ = builder_.addMaterial(m);
      }
      return defaultMaterial_;
    }
    if (size_t(index) >= model_.materials.size()) throw InputError(source_, "material " + std::to_string(index) + " does not exist");
    if (materialIds_[size_t(index)] != UINT32_MAX) return materialIds_[size_t(index)];
    const tinygltf::Material& gm = model_.materials[size_t(index)];
    std::vector<std::string> warnings;
    Material m = convertGltfMaterial(gm, warnings);
    for (const std::string& w : warnings) warn(w);
    const std::string who = "material '" + gm.name + "'";
    const auto& pbr = gm.pbrMetallicRoughness;
    const auto use = [](const auto& info) { return TextureUse{info.index, info.texCoord, info.extensions}; };
    m.baseColorTexture = textureFor(use(pbr.baseColorTexture),
                                    m.hasCoverage() ? TexelEncoding::SrgbWithAlpha : TexelEncoding::Srgb,
                                    who + " baseColorTexture");
    if (m.isEmissive()) m.emissionTexture = textureFor(use(gm.emissiveTexture), TexelEncoding::Srgb, who + " emissiveTexture");
    // extras.phong sets the lobes directly: no per-hit metallic-roughness then.
    const bool phongGiven = gm.extras.IsObject() && gm.extras.Has("phong");
    if (!phongGiven)
      m.metallicRoughnessTexture = textureFor(use(pbr.metallicRoughnessTexture), TexelEncoding::Linear, who + " metallicRoughnessTexture");
    else if (pbr.metallicRoughnessTexture.index >= 0)
      warn(who + ": metallicRoughnessTexture is ignored under extras.phong");
    m.normalTexture = textureFor(use(gm.normalTexture), TexelEncoding::Linear, who + " normalTexture");
    return materialIds_[size_t(index)] = builder_.addMaterial(m);
  }

  void addMesh(int index, const mat4& world) {
    if (size_t(index) >= model_.meshes.size()) throw InputError(source_, "mesh " + std::to_string(index) + " does not exist");
    const tinygltf::Mesh& mesh = model_.meshes[size_t(index)];
    const mat3 linear(world);
    const mat3 normalMatrix = glm::transpose(glm::inverse(linear));
    const bool mirrored = glm::determinant(linear) < 0.0f;
    for (const tinygltf::Primitive& prim : mesh.primitives) {
      // Unnamed meshes by index: otherwise their (de-duplicated) warnings would merge.
      const std::string who = mesh.name.empty() ? "mesh " + std::to_string(index) : "mesh '" + mesh.name + "'";
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          prim.mode != TINYGLTF_MODE_TRIANGLE_FAN && prim.mode != -1) {
        const bool pointsOrLines = prim.mode >= TINYGLTF_MODE_POINTS && prim.mode <= TINYGLTF_MODE_LINE_STRIP;
        warn(who + ": primitive mode " + std::to_string(prim.mode) +
             (pointsOrLines ? " (points or lines)" : " (not a glTF mode)") + " is ignored");
        continue;
      }
      if (!prim.targets.empty()) warn(who + ": morph targets are ignored");
      for (const auto& [attribute, accessor] : prim.attributes)
        if (attribute.rfind("COLOR_", 0) == 0 && attribute != "COLOR_0")
          warn(who + ": vertex colours " + attribute + " are ignored; COLOR_0 is the one glTF multiplies in");
      const uint32_t material = materialFor(prim.material);
      const Material& mat = builder_.scene().materials[material];
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) throw InputError(source_, who + " has a primitive without POSITION");
      std::vector<vec3> p = readVec3Accessor(model_, pos->second, source_);
      std::vector<vec3> n;
      std::vector<vec2> uv;
      auto nrm = prim.attributes.find("NORMAL");
      if (nrm != prim.attributes.end()) n = readVec3Accessor(model_, nrm->second, source_);
      auto tc = prim.attributes.find("TEXCOORD_0");
      if (tc != prim.attributes.end()) uv = readVec2Accessor(model_, tc->second, source_);
      if (!n.empty() && n.size() != p.size()) throw InputError(source_, who + ": NORMAL count differs from POSITION count");
      if (!uv.empty() && uv.size() != p.size()) throw InputError(source_, who + ": TEXCOORD_0 count differs from POSITION count");
      VertexExtras extras;
      if (auto c = prim.attributes.find("COLOR_0"); c != prim.attributes.end()) {
        extras.colors = readColorAccessor(model_, c->second, source_);
        if (extras.colors.size() != p.size()) throw InputError(source_, who + ": COLOR_0 count differs from POSITION count");
        // glTF's colours lie in [0, 1]: more would make the BRDF gain energy, less a negative radiance.
        bool clamped = false;
        for (vec4& col : extras.colors) {
          const vec4 in = col;
          col = glm::clamp(col, vec4(0.0f), vec4(1.0f));
          for (int k = 0; k < 4; ++k)
            if (!(col[k] == col[k])) col[k] = 1.0f;  // NaN: white, no coverage change
          clamped = clamped || !(in == col);
        }
        if (clamped) warn(who + ": COLOR_0 outside [0, 1] (or not a number) is clamped to it");
      }
      const bool wantsTexCoord1 = mat.baseColorTexture.texCoord == 1 || mat.metallicRoughnessTexture.texCoord == 1 ||
                                  mat.normalTexture.texCoord == 1 || mat.emissionTexture.texCoord == 1;
      if (auto t1 = prim.attributes.find("TEXCOORD_1"); wantsTexCoord1 && t1 != prim.attributes.end()) {
        extras.uvs1 = readVec2Accessor(model_, t1->second, source_);
        if (extras.uvs1.size() != p.size()) throw InputError(source_, who + ": TEXCOORD_1 count differs from POSITION count");
      } else if (wantsTexCoord1) {
        warn(who + ": a texture names TEXCOORD_1, which the mesh lacks; it is sampled at uv (0, 0)");
        extras.uvs1.assign(p.size(), vec2(0.0f));
      }
      const bool normalMapped = mat.normalTexture.used();
      auto tan = prim.attributes.find("TANGENT");
      if (normalMapped && tan != prim.attributes.end()) {
        extras.tangents = readVec4Accessor(model_, tan->second, source_);
        if (extras.tangents.size() != p.size()) throw InputError(source_, who + ": TANGENT count differs from POSITION count");
      }

      std::vector<uint32_t> idx;
      if (prim.indices >= 0) {
        idx = readIndexAccessor(model_, prim.indices, source_);
      } else {
        idx.resize(p.size());
        for (size_t i = 0; i < p.size(); ++i) idx[i] = uint32_t(i);
      }
      for (uint32_t i : idx)
        if (i >= p.size()) throw InputError(source_, who + ": index " + std::to_string(i) + " is out of range");
      if ((prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == -1) && idx.size() % 3 != 0)
        warn(who + ": " + std::to_string(idx.size()) + " indices are not whole triangles; the last " +
             std::to_string(idx.size() % 3) + " are ignored");
      idx = toTriangleList(idx, prim.mode);
      if (uv.empty() && materialUsesTexture(prim.material))
        warn(who + ": a texture without TEXCOORD_0; it is sampled at uv (0, 0)");
      if (normalMapped && extras.tangents.empty() && uv.empty())
        warn(who + ": a normal map without TANGENT or TEXCOORD_0 to make tangents from; the map is not applied");

      for (vec3& v : p) v = vec3(world * vec4(v, 1.0f));
      for (vec3& v : n) {
        v = normalMatrix * v;
        const float len = glm::length(v);
        v = len > 0.0f ? v / len : vec3(0.0f);
      }
      // The tangent is a direction on the surface: the linear part carries it.
      // A mirror turns the frame's handedness, so the bitangent sign turns too.
      for (vec4& t : extras.tangents) {
        const vec3 d = linear * vec3(t);
        const float len = glm::length(d);
        t = vec4(len > 0.0f ? d / len : vec3(0.0f), (t.w < 0.0f) != mirrored ? -1.0f : 1.0f);
      }
      // A mirroring transform turns counter-clockwise into clockwise: swap to keep the front side.
      if (mirrored)
        for (size_t i = 0; i + 2 < idx.size(); i += 3) std::swap(idx[i + 1], idx[i + 2]);
      // In world space, after the transform: the frame comes out world-space and right-handed as it is.
      if (normalMapped && extras.tangents.empty() && !uv.empty()) extras.tangents = generateTangents(p, n, uv, idx);
      builder_.addMesh(p, n, uv, idx, material, extras);
    }
  }

  bool materialUsesTexture(int index) const {
    if (index < 0 || size_t(index) >= model_.materials.size()) return false;
    const tinygltf::Material& gm = model_.materials[size_t(index)];
    return gm.pbrMetallicRoughness.baseColorTexture.index >= 0 || gm.emissiveTexture.index >= 0 ||
           gm.pbrMetallicRoughness.metallicRoughnessTexture.index >= 0 || gm.normalTexture.index >= 0;
  }

  static std::vector<uint32_t> toTriangleList(const std::vector<uint32_t>& idx, int mode) {
    if (mode == TINYGLTF_MODE_TRIANGLES || mode == -1) {
      std::vector<uint32_t> out(idx.begin(), idx.begin() + (idx.size() / 3) * 3);
      return out;
    }
    std::vector<uint32_t> out;
    for (size_t i = 2; i < idx.size(); ++i) {
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        if (i % 2 == 0) out.insert(out.end(), {idx[i - 2], idx[i - 1], idx[i]});
        else out.insert(out.end(), {idx[i - 1], idx[i - 2], idx[i]});
      } else {
        out.insert(out.end(), {idx[0], idx[i - 1], idx[i]});
      }
    }
    return out;
  }

  const tinygltf::Model& model_;
  std::string source_;
  SceneBuilder& builder_;
  const GltfLoadOptions& options_;
  std::string loaderWarnings_;
  std::vector<uint32_t> materialIds_;
  uint32_t defaultMaterial_ = UINT32_MAX;
  std::map<std::pair<int, TexelEncoding>, int> textureIds_;
  std::vector<uint64_t> meshVertices_;  // per mesh: the POSITION elements its triangle primitives copy

  std::set<int> onPath_;
  std::set<int> visited_;
};

bool looksBinary(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 4 && bytes[0] == 'g' && bytes[1] == 'l' && bytes[2] == 'T' && bytes[3] == 'F';
}

void loadFrom(const std::vector<unsigned char>& bytes, const std::string& baseDir, const std::string& source,
              SceneBuilder& builder, const GltfLoadOptions& options) {
  if (bytes.empty()) throw InputError(source, "file is empty");
  FileAccess access;
  std::error_code ec;
  access.baseDir = baseDir.empty() ? std::string() : fs::weakly_canonical(fs::path(baseDir), ec).string();
  access.sandbox = options.sandboxExternalFiles;
  access.maxBytes = options.maxExternalFileBytes;

  tinygltf::TinyGLTF loader;
  tinygltf::FsCallbacks callbacks{&fileExists, &expandPath, &readWholeFile, &writeWholeFile, &access};
  loader.SetFsCallbacks(callbacks);
  loader.SetImageLoader(&keepImageBytes, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok;
  if (looksBinary(bytes)) {
    if (bytes.size() > UINT32_MAX) throw InputError(source, "file too large");
    // tinygltf reads a GLB of any version number; only 2 is glTF 2.0.
    const uint32_t version =
        bytes.size() >= 8 ? uint32_t(bytes[4]) | uint32_t(bytes[5]) << 8 | uint32_t(bytes[6]) << 16 | uint32_t(bytes[7]) << 24 : 0;
    if (bytes.size() >= 8 && version != 2)
      throw InputError(source, "GLB container version " + std::to_string(version) + " (glTF 2.0 is version 2)");
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), access.baseDir);
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                    unsigned(bytes.size()), access.baseDir);
  }
  if (!ok) {
    std::string msg = err.empty() ? "not a valid glTF file" : err;
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    for (char& c : msg)
      if (c == '\n') c = ';';
    throw InputError(source, "invalid glTF: " + msg);
  }
  Converter(model, source, builder, options, warn).run();
}

}  // namespace

std::optional<LightUnits> parseLightUnits(const std::string& name) {
  if (name == "photometric") return LightUnits::Photometric;
  if (name == "watts") return LightUnits::Watts;
  return std::nullopt;
}

void loadGltfFile(const std::string& path, SceneBuilder& builder, const GltfLoadOptions& options) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path, "is a directory, not a .glb or .gltf file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, "cannot read file");
  std::string dir = fs::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  loadFrom(bytes, dir, path, builder, options);
}

void loadGltfMemory(const std::vector<unsigned char>& bytes, const std::string& baseDir, const std::string& source,
                    SceneBuilder& builder, const GltfLoadOptions& options) {
  loadFrom(bytes, baseDir, source, builder, options);
}

}  // namespace tessera
