#pragma once
// Assembles a Scene from meshes, materials, lights, a camera and an
// environment. The glTF loader and the tests build scenes the same way.
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>
#include "scene.h"

namespace tessera {

// The per-vertex attributes a mesh may carry beyond position, normal and
// uv; each empty where the mesh has none (Scene keeps an attribute only once
// some mesh has it).
struct VertexExtras {
  std::vector<vec4> colors;    // COLOR_0, RGBA
  std::vector<vec2> uvs1;      // TEXCOORD_1
  std::vector<vec4> tangents;  // world space, w = bitangent sign
};

class SceneBuilder {
 public:
  SceneBuilder();

  uint32_t addMaterial(const Material& m);
  int addTexture(Texture t);

  // A world-space indexed triangle mesh; normals and uvs may be empty.
  // Triangles with a non-finite vertex are dropped with a warning.
  void addMesh(const std::vector<vec3>& positions, const std::vector<vec3>& normals,
               const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices, uint32_t material,
               const VertexExtras& extras = {});

  // A parallelogram corner + s*edgeU + t*edgeV; its front (emitting) side is cross(edgeU, edgeV).
  void addQuad(const vec3& corner, const vec3& edgeU, const vec3& edgeV, uint32_t material);
  // A UV sphere with smooth normals; `inward` puts the front side inside.
  void addSphere(const vec3& centre, float radius, uint32_t material, int rings = 48, bool inward = false);

  void addPunctualLight(const PunctualLight& light);
  void setCamera(const Camera& camera);
  void setEnvironment(Environment environment);
  void warn(const std::string& message);

  std::unique_ptr<Scene> build();  // defined in scene_trace.cpp (Embree)
  // No BVH (Scene::commitWithoutTracing): tessera-validate, which links no Embree.
  std::unique_ptr<Scene> buildWithoutTracing();
  Scene& scene() { return *scene_; }

 private:
  std::unique_ptr<Scene> finish();  // the warnings, then the scene, to commit
  std::unique_ptr<Scene> scene_;
  size_t droppedTriangles_ = 0;
  std::unordered_set<std::string> warned_;
};

}  // namespace tessera
