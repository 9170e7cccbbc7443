#include "scene_builder.h"

#include <algorithm>
#include <cmath>

#include <cmath>
#include <stdexcept>

namespace tessera {

SceneBuilder::SceneBuilder() : scene_(std::make_unique<Scene>()) {}

namespace {

// Appends a mesh's `count` values of an optional attribute (its own, or
// `fallback` where it has none) once any mesh has had it; the vertices
// before the first such mesh get `fallback` then.
template <typename T>
void appendAttribute(std::vector<T>& scene, const std::vector<T>& mesh, size_t verticesBefore, size_t count,
                     const T& fallback) {
  if (scene.empty() && mesh.empty()) return;
  if (scene.empty()) scene.assign(verticesBefore, fallback);
  for (size_t i = 0; i < count; ++i) {
    T v = i < mesh.size() ? mesh[i] : fallback;
    bool finite = true;
    for (int k = 0; k < int(v.length()); ++k) finite = finite && std::isfinite(v[k]);
    scene.push_back(finite ? v : fallback);
  }
}

}  // namespace

uint32_t SceneBuilder::addMaterial(const Material& m) {
  scene_->materials.push_back(m);
  return uint32_t(scene_->materials.size() - 1);
}

int SceneBuilder::addTexture(Texture t) {
  scene_->textures.push_back(std::move(t));
  return int(scene_->textures.size() - 1);
}

void SceneBuilder::addMesh(const std::vector<vec3>& positions, const std::vector<vec3>& normals,
                           const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices, uint32_t material,
                           const VertexExtras& extras) {
  if (indices.size() % 3 != 0) throw std::invalid_argument("addMesh: index count is not a multiple of 3");
  if (material >= scene_->materials.size()) throw std::invalid_argument("addMesh: unknown material");
  Scene& s = *scene_;
  const uint32_t base = uint32_t(s.positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    s.positions.push_back(positions[i]);
    vec3 n = i < normals.size() ? normals[i] : vec3(0.0f);
    if (!(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z))) n = vec3(0.0f);
    s.normals.push_back(n);
    vec2 uv = i < uvs.size() ? uvs[i] : vec2(0.0f);
    if (!(std::isfinite(uv.x) && std::isfinite(uv.y))) uv = vec2(0.0f);
    s.uvs.push_back(uv);
  }
  appendAttribute(s.colors, extras.colors, base, positions.size(), vec4(1.0f));
  appendAttribute(s.uvs1, extras.uvs1, base, positions.size(), vec2(0.0f));
  appendAttribute(s.tangents, extras.tangents, base, positions.size(), vec4(0.0f, 0.0f, 0.0f, 1.0f));
  for (size_t i = 0; i < indices.size(); i += 3) {
    Triangle t;
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      if (indices[i + k] >= positions.size()) throw std::invalid_argument("addMesh: index out of range");
      t.v[k] = base + indices[i + k];
      ok = ok && isUsableCoordinate(positions[indices[i + k]]);
    }
    t.material = material;
    if (ok)
      s.triangles.push_back(t);
    else
      ++droppedTriangles_;
  }
}

void SceneBuilder::addQuad(const vec3& corner, const vec3& edgeU, const vec3& edgeV, uint32_t material) {
  const vec3 n = glm::normalize(glm::cross(edgeU, edgeV));
  addMesh({corner, corner + edgeU, corner + edgeU + edgeV, corner + edgeV}, {n, n, n, n},
          {vec2(0, 0), vec2(1, 0), vec2(1, 1), vec2(0, 1)}, {0, 1, 2, 0, 2, 3}, material);
}

void SceneBuilder::addSphere(const vec3& centre, float radius, uint32_t material, int rings, bool inward) {
  const int segments = 2 * rings;
  std::vector<vec3> p, n;
  std::vector<vec2> uv;
  std::vector<uint32_t> idx;
  for (int r = 0; r <= rings; ++r) {
    const float theta = kPi * float(r) / float(rings);
    for (int s = 0; s <= segments; ++s) {
      const float phi = kTwoPi * float(s) / float(segments);
      const vec3 d(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
      p.push_back(centre + radius * d);
      n.push_back(inward ? -d : d);
      uv.emplace_back(float(s) / float(segments), float(r) / float(rings));
    }
  }
  const uint32_t row = uint32_t(segments + 1);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = uint32_t(r) * row + uint32_t(s), b = a + row;
      // Counter-clockwise seen from outside (normal d): a, a+1, b+1 and a, b+1, b.
      if (!inward) {
        idx.insert(idx.end(), {a, a + 1, b + 1, a, b + 1, b});
      } else {
        idx.insert(idx.end(), {a, b + 1, a + 1, a, b, b + 1});
      }
    }
  addMesh(p, n, uv, idx, material);
}

void SceneBuilder::addPunctualLight(const PunctualLight& light) {
  PunctualLight l = light;
  if (l.type == PunctualType::Spot) {
    // Within the hemisphere around its direction, the inner cone inside the
    // outer (NaN becomes the hemisphere): the light tree's cone bounds
    // (light_tree.h) hold for such spots only.
    l.cosOuter = std::clamp(std::isnan(l.cosOuter) ? 0.0f : l.cosOuter, 0.0f, 1.0f);
    l.cosInner = std::clamp(std::isnan(l.cosInner) ? l.cosOuter : l.cosInner, l.cosOuter, 1.0f);
  }
  scene_->punctualLights.push_back(l);
}
void SceneBuilder::setCamera(const Camera& camera) { scene_->camera = camera; }
void SceneBuilder::setEnvironment(Environment environment) { scene_->environment = std::move(environment); }
void SceneBuilder::warn(const std::string& message) {
  // Once each: a mesh instanced by a thousand nodes says so once.
  if (warned_.insert(message).second) scene_->warnings.push_back(message);
}

std::unique_ptr<Scene> SceneBuilder::finish() {
  if (droppedTriangles_ > 0)
    warn(std::to_string(droppedTriangles_) + " triangle(s) with a vertex that is not finite or lies beyond +-1e15 dropped");
  return std::move(scene_);
}

std::unique_ptr<Scene> SceneBuilder::buildWithoutTracing() {
  std::unique_ptr<Scene> scene = finish();
  scene->commitWithoutTracing();
  return scene;
}

}  // namespace tessera
