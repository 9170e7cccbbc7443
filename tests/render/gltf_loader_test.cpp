// The glTF loader (worker/render/gltf_loader.cpp) against CONTRACT "Scene
// conventions": the generated scenes, small hand-written hostile or unusual
// files, and (when ../shared/data is present) the outside scenes and probes
// whose facts shared/data/SOURCES.md states.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "render/environment.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/gltf_material.h"
#include "render/image_io.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "mini_gltf.h"

namespace tessera {
namespace {

namespace fs = std::filesystem;

// ------------------------------------------------------------------ helpers

std::string envOr(const char* name, const std::string& fallback = "") {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

std::string generated(const std::string& name) { return envOr("TESSERA_SCENES_DIR", "scenes") + "/" + name; }

// A fresh scratch folder per test (ctest runs tests in parallel).
fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::path(envOr("TESSERA_TEST_TMP", fs::temp_directory_path().string())) / "gltf_loader" /
                 (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeText(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary);
  f << text;
}

std::unique_ptr<Scene> load(const std::string& path, const GltfLoadOptions& options = {}) {
  SceneBuilder builder;
  loadGltfFile(path, builder, options);
  return builder.build();
}

bool anyWarningContains(const Scene& s, const std::string& needle) {
  for (const std::string& w : s.warnings)
    if (w.find(needle) != std::string::npos) return true;
  return false;
}

std::string allWarnings(const Scene& s) {
  std::string all;
  for (const std::string& w : s.warnings) all += "  " + w + "\n";
  return all;
}

const Material* materialNamed(const Scene& s, const std::string& name) {
  for (const Material& m : s.materials)
    if (m.name == name) return &m;
  return nullptr;
}

size_t trianglesWithMaterial(const Scene& s, const std::string& name) {
  size_t n = 0;
  for (const Triangle& t : s.triangles)
    if (s.materials[t.material].name == name) ++n;
  return n;
}

vec3 geometricNormal(const Scene& s, size_t tri) {
  const Triangle& t = s.triangles[tri];
  return glm::normalize(glm::cross(s.positions[t.v[1]] - s.positions[t.v[0]], s.positions[t.v[2]] - s.positions[t.v[0]]));
}

// The world-space corners of every triangle, in order: two scenes with the
// same list are the same geometry, whatever the vertex sharing.
std::vector<float> triangleSoup(const Scene& s) {
  std::vector<float> out;
  for (const Triangle& t : s.triangles)
    for (int k = 0; k < 3; ++k) {
      const vec3& p = s.positions[t.v[k]];
      out.insert(out.end(), {p.x, p.y, p.z});
    }
  return out;
}

void expectColorNear(const Color& got, const Color& want, float tol, const std::string& what) {
  EXPECT_NEAR(got.r, want.r, tol) << what;
  EXPECT_NEAR(got.g, want.g, tol) << what;
  EXPECT_NEAR(got.b, want.b, tol) << what;
}

void expectVecNear(const vec3& got, const vec3& want, float tol, const std::string& what) {
  EXPECT_NEAR(got.x, want.x, tol) << what;
  EXPECT_NEAR(got.y, want.y, tol) << what;
  EXPECT_NEAR(got.z, want.z, tol) << what;
}

// Runs `f`, which must throw InputError whose source is `path` and whose
// message contains every one of `words`.
void expectInputError(const std::function<void()>& f, const std::string& path, const std::vector<std::string>& words) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path) << e.what();
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "the message must be one line: " << msg;
    for (const std::string& w : words) EXPECT_NE(msg.find(w), std::string::npos) << "'" << w << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError for " << path << ", got " << typeid(e).name() << ": " << e.what();
  }
}

// ------------------------------------------------------------------ generated scenes

TEST(GltfLoader, CornellCountsAndCamera) {
  const auto s = load(generated("cornell.glb"));
  // 5 walls + light + two boxes of 6 quads: (5 + 1 + 12) x 2 triangles.
  EXPECT_EQ(s->triangles.size(), 36u);
  EXPECT_EQ(s->emissiveTriangleCount(), 2u);
  EXPECT_EQ(trianglesWithMaterial(*s, "light"), 2u);
  EXPECT_EQ(trianglesWithMaterial(*s, "red"), 2u);
  EXPECT_EQ(trianglesWithMaterial(*s, "green"), 2u);
  EXPECT_EQ(trianglesWithMaterial(*s, "white"), 6u + 24u);
  EXPECT_TRUE(s->punctualLights.empty());
  EXPECT_FALSE(s->environment.has_value());
  EXPECT_TRUE(s->warnings.empty()) << allWarnings(*s);
  // The camera at (0, 1, 3.4) looking at (0, 1, 0), yfov 0.75.
  ASSERT_TRUE(s->camera.has_value());
  expectVecNear(s->camera->position, vec3(0, 1, 3.4f), 1e-5f, "camera position");
  expectVecNear(s->camera->forward, vec3(0, 0, -1), 1e-5f, "camera forward");
  expectVecNear(s->camera->up, vec3(0, 1, 0), 1e-5f, "camera up");
  expectVecNear(s->camera->right, vec3(1, 0, 0), 1e-5f, "camera right");
  EXPECT_NEAR(s->camera->yfov, 0.75f, 1e-6f);
  // Bounds: the 2 m box.
  expectVecNear(s->boundsMin(), vec3(-1, 0, -1), 1e-5f, "bounds min");
  expectVecNear(s->boundsMax(), vec3(1, 2, 1), 1e-5f, "bounds max");
  // The light faces down (normal -Y, counter-clockwise winding).
  for (size_t t = 0; t < s->triangles.size(); ++t)
    if (s->materials[s->triangles[t].material].name == "light") {
      EXPECT_NEAR(geometricNormal(*s, t).y, -1.0f, 1e-5f);
      EXPECT_NEAR(s->positions[s->triangles[t].v[0]].y, 1.98f, 1e-5f);
    }
}

TEST(GltfLoader, LambertianMapping) {
  // metallic 0, roughness 1 is exactly Lambertian with albedo = baseColor.
  const auto s = load(generated("cornell.glb"));
  const std::map<std::string, Color> albedo = {{"white", Color(0.73f, 0.73f, 0.73f)},
                                               {"red", Color(0.63f, 0.065f, 0.05f)},
                                               {"green", Color(0.14f, 0.45f, 0.091f)}};
  for (const auto& [name, a] : albedo) {
    const Material* m = materialNamed(*s, name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(m->kdFactor, a) << name;
    EXPECT_EQ(m->ksConstant, Color(0.0f)) << name;
    EXPECT_EQ(m->ksTint, Color(0.0f)) << name;
    EXPECT_EQ(m->exponent, 0.0f) << name;
    EXPECT_EQ(m->baseColorTexture.index, -1) << name;
    EXPECT_FALSE(m->isEmissive()) << name;
    EXPECT_FALSE(m->doubleSided) << name;
  }
}

TEST(GltfLoader, EmissiveStrengthMultipliesEmission) {
  const auto s = load(generated("cornell.glb"));
  const Material* light = materialNamed(*s, "light");
  ASSERT_NE(light, nullptr);
  // emissiveFactor (1, 0.85, 0.6) x KHR_materials_emissive_strength 15.
  expectColorNear(light->emission, Color(15.0f, 12.75f, 9.0f), 1e-4f, "light emission");
  EXPECT_EQ(light->kdFactor, Color(0.78f));
}

TEST(GltfLoader, ExtrasPhongSetsParametersDirectly) {
  const auto g = load(generated("cornell_glossy.glb"));
  const Material* glossy = materialNamed(*g, "glossy");
  ASSERT_NE(glossy, nullptr);
  EXPECT_EQ(glossy->kdFactor, Color(0.1f));
  EXPECT_EQ(glossy->ksConstant, Color(0.8f));
  EXPECT_EQ(glossy->ksTint, Color(0.0f));
  EXPECT_EQ(glossy->exponent, 200.0f);
  // Walls and light as in cornell.glb, the short box replaced by a sphere of
  // 32 rings x 64 segments x 2 triangles.
  EXPECT_EQ(g->triangles.size(), 24u + 32u * 64u * 2u);
  EXPECT_EQ(trianglesWithMaterial(*g, "glossy"), 32u * 64u * 2u);
  EXPECT_EQ(g->emissiveTriangleCount(), 2u);
  EXPECT_TRUE(g->warnings.empty()) << allWarnings(*g);

  const auto p = load(generated("probe_scene.glb"));
  const Material* shiny = materialNamed(*p, "shiny");
  ASSERT_NE(shiny, nullptr);
  EXPECT_EQ(shiny->kdFactor, Color(0.05f));
  EXPECT_EQ(shiny->ksConstant, Color(0.9f));
  EXPECT_EQ(shiny->exponent, 1000.0f);
}

TEST(GltfLoader, ProbeSceneCounts) {
  const auto s = load(generated("probe_scene.glb"));
  EXPECT_EQ(s->triangles.size(), 2u + 2u * 32u * 64u * 2u);
  EXPECT_EQ(s->emissiveTriangleCount(), 0u);
  EXPECT_TRUE(s->punctualLights.empty());
  ASSERT_TRUE(s->camera.has_value());
  expectVecNear(s->camera->position, vec3(0, 1.3f, 3.6f), 1e-5f, "camera position");
  EXPECT_NEAR(s->camera->yfov, 0.6f, 1e-6f);
  const vec3 toTarget = glm::normalize(vec3(0, 0.45f, 0) - vec3(0, 1.3f, 3.6f));
  expectVecNear(s->camera->forward, toTarget, 1e-5f, "camera forward");
  const Material* diffuse = materialNamed(*s, "diffuse");
  ASSERT_NE(diffuse, nullptr);
  EXPECT_EQ(diffuse->kdFactor, Color(0.8f, 0.3f, 0.2f));
}

TEST(GltfLoader, GltfAndGlbGiveTheSameScene) {
  const auto a = load(generated("cornell.gltf"));
  const auto b = load(generated("cornell.glb"));
  ASSERT_EQ(a->triangles.size(), b->triangles.size());
  EXPECT_EQ(triangleSoup(*a), triangleSoup(*b));
  ASSERT_EQ(a->materials.size(), b->materials.size());
  for (size_t i = 0; i < a->materials.size(); ++i) {
    EXPECT_EQ(a->materials[i].name, b->materials[i].name);
    EXPECT_EQ(a->materials[i].kdFactor, b->materials[i].kdFactor);
    EXPECT_EQ(a->materials[i].emission, b->materials[i].emission);
  }
  for (size_t t = 0; t < a->triangles.size(); ++t)
    EXPECT_EQ(a->materials[a->triangles[t].material].name, b->materials[b->triangles[t].material].name);
  EXPECT_EQ(a->normals, b->normals);
  ASSERT_TRUE(a->camera && b->camera);
  EXPECT_EQ(a->camera->position, b->camera->position);
  EXPECT_EQ(a->camera->forward, b->camera->forward);
}

TEST(GltfLoader, LoadFromMemoryMatchesFile) {
  std::ifstream f(generated("cornell.glb"), std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  SceneBuilder builder;
  loadGltfMemory(bytes, "", "upload.glb", builder);
  const auto m = builder.build();
  const auto d = load(generated("cornell.glb"));
  EXPECT_EQ(triangleSoup(*m), triangleSoup(*d));
}

TEST(GltfLoader, MetallicRoughnessMapping) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh(",\"material\":0") + R"(,
"materials":[{"name":"metal","pbrMetallicRoughness":{"baseColorFactor":[0.9,0.5,0.1,1],"metallicFactor":1,"roughnessFactor":0.5}},
             {"name":"plastic","pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"metallicFactor":0,"roughnessFactor":0.5}}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0)";
  writeText(dir / "m.gltf", t.g.document(body));
  const auto s = load((dir / "m.gltf").string());
  const Material* metal = materialNamed(*s, "metal");
  ASSERT_NE(metal, nullptr);
  // metallic 1: no diffuse, ks = baseColor; e = 2 / a^2 - 2 with a = r^2.
  EXPECT_EQ(metal->kdFactor, Color(0.0f));
  EXPECT_EQ(metal->ksConstant, Color(0.0f));
  expectColorNear(metal->ksTint, Color(0.9f, 0.5f, 0.1f), 1e-6f, "metal ks");
  EXPECT_NEAR(metal->exponent, 2.0f / (0.25f * 0.25f) - 2.0f, 1e-3f);  // a = 0.25: e = 30
  // The material no primitive uses is not loaded; the library function gives the same mapping.
  PbrParameters p;
  p.baseColor = Color(0.5f);
  p.metallic = 0.0f;
  p.roughness = 0.5f;
  const Material plastic = phongFromMetallicRoughness(p);
  EXPECT_NEAR(plastic.kdFactor.r, 0.5f * (1.0f - 0.02f), 1e-6f);
  EXPECT_NEAR(plastic.ksConstant.r, 0.02f, 1e-6f);
  EXPECT_LE(maxComponent(plastic.kdFactor + plastic.ksConstant), 1.0f);
}

TEST(GltfLoader, PrimitiveWithoutMaterialGetsTheDefault) {
  const fs::path dir = scratch();
  OneTriangle t;
  writeText(dir / "d.gltf", t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"));
  const auto s = load((dir / "d.gltf").string());
  ASSERT_EQ(s->triangles.size(), 1u);
  const Material& m = s->materials[s->triangles[0].material];
  // glTF's default material: base colour 1, metallic 1, roughness 1.
  EXPECT_EQ(m.kdFactor, Color(0.0f));
  EXPECT_EQ(m.ksTint, Color(1.0f));
  EXPECT_FALSE(m.isEmissive());
  EXPECT_FALSE(s->camera.has_value());  // none in the file: the renderer frames the bounds
}

TEST(GltfLoader, EmissionWithoutStrengthIsTheFactor) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh(",\"material\":0") + R"(,
"materials":[{"name":"glow","emissiveFactor":[0.25,0.5,1.0],"doubleSided":true}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  writeText(dir / "e.gltf", t.g.document(body));
  const auto s = load((dir / "e.gltf").string());
  const Material* glow = materialNamed(*s, "glow");
  ASSERT_NE(glow, nullptr);
  EXPECT_EQ(glow->emission, Color(0.25f, 0.5f, 1.0f));
  EXPECT_TRUE(glow->doubleSided);
  EXPECT_EQ(s->emissiveTriangleCount(), 1u);
}

// ------------------------------------------------------------------ hostile structures

TEST(GltfLoaderHostile, AccessorPastTheEndOfItsBuffer) {
  const fs::path dir = scratch();
  OneTriangle t;
  // Claims 1000 vertices in a 36-byte view.
  const int bad = t.g.addAccessor("{\"bufferView\":0,\"componentType\":5126,\"count\":1000,\"type\":\"VEC3\"}");
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(bad) +
                           "},\"indices\":" + std::to_string(t.idx) +
                           "}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p = (dir / "past_end.gltf").string();
  writeText(p, t.g.document(body));
  expectInputError([&] { load(p); }, p, {"accessor " + std::to_string(bad), "past the end"});

  // An accessor offset beyond its view.
  OneTriangle u;
  const int off = u.g.addAccessor(
      "{\"bufferView\":0,\"byteOffset\":32,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}");
  const std::string body2 = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(off) +
                            "}}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p2 = (dir / "offset.gltf").string();
  writeText(p2, u.g.document(body2));
  expectInputError([&] { load(p2); }, p2, {"accessor"});
}

TEST(GltfLoaderHostile, BufferViewPastTheEndOfItsBuffer) {
  const fs::path dir = scratch();
  OneTriangle t;
  t.g.addRawView("{\"buffer\":0,\"byteOffset\":16,\"byteLength\":4096}");
  const int bad = t.g.addAccessor("{\"bufferView\":3,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}");
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(bad) +
                           "}}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p = (dir / "view_past_end.gltf").string();
  writeText(p, t.g.document(body));
  expectInputError([&] { load(p); }, p, {});
}

TEST(GltfLoaderHostile, IndexOutOfRange) {
  const fs::path dir = scratch();
  MiniGltf g;
  const int pos = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)});
  const int idx = g.indices({0, 1, 7});
  const std::string body = "\"meshes\":[{\"name\":\"m\",\"primitives\":[{\"attributes\":{\"POSITION\":" +
                           std::to_string(pos) + "},\"indices\":" + std::to_string(idx) +
                           "}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p = (dir / "index.gltf").string();
  writeText(p, g.document(body));
  expectInputError([&] { load(p); }, p, {"index 7", "out of range"});
}

TEST(GltfLoaderHostile, IndicesOfAFloatType) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(t.pos) +
                           "},\"indices\":" + std::to_string(t.nrm) +
                           "}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p = (dir / "float_indices.gltf").string();
  writeText(p, t.g.document(body));
  expectInputError([&] { load(p); }, p, {"accessor"});
}

TEST(GltfLoaderHostile, NodeCycle) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string p = (dir / "cycle.gltf").string();
  writeText(p, t.g.document(t.mesh() + R"(,"nodes":[{"children":[1]},{"children":[2],"mesh":0},{"children":[0]}],
"scenes":[{"nodes":[0]}])"));
  expectInputError([&] { load(p); }, p, {"cycle"});

  const std::string q = (dir / "self.gltf").string();
  writeText(q, t.g.document(t.mesh() + R"(,"nodes":[{"children":[0],"mesh":0}],"scenes":[{"nodes":[0]}])"));
  expectInputError([&] { load(q); }, q, {"cycle"});
}

TEST(GltfLoaderHostile, SharedChildrenDoNotExplode) {
  // Not a cycle but a DAG: each node names the next one twice. Expanding it
  // as a tree would visit 2^20 nodes (2^n for n levels); glTF requires disjoint trees, so the
  // loader must reject it (quickly) instead of hanging.
  const fs::path dir = scratch();
  OneTriangle t;
  std::string nodes = "\"nodes\":[";
  for (int i = 0; i < 20; ++i) nodes += "{\"children\":[" + std::to_string(i + 1) + "," + std::to_string(i + 1) + "]},";
  nodes += "{\"mesh\":0}]";
  const std::string p = (dir / "dag.gltf").string();
  writeText(p, t.g.document(t.mesh() + "," + nodes + ",\"scenes\":[{\"nodes\":[0]}]"));
  expectInputError([&] { load(p); }, p, {"parent"});
}

TEST(GltfLoaderHostile, MissingMeshNodeMaterialAndLight) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string a = (dir / "mesh.gltf").string();
  writeText(a, t.g.document(t.mesh() + R"(,"nodes":[{"mesh":5}],"scenes":[{"nodes":[0]}])"));
  expectInputError([&] { load(a); }, a, {"mesh 5"});

  const std::string b = (dir / "node.gltf").string();
  writeText(b, t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0, 9]}])"));
  expectInputError([&] { load(b); }, b, {"node 9"});

  const std::string c = (dir / "material.gltf").string();
  writeText(c, t.g.document(t.mesh(",\"material\":3") + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"));
  expectInputError([&] { load(c); }, c, {"material 3"});

  const std::string d = (dir / "light.gltf").string();
  writeText(d, t.g.document(t.mesh() + R"(,"extensionsUsed":["KHR_lights_punctual"],
"nodes":[{"mesh":0},{"extensions":{"KHR_lights_punctual":{"light":4}}}],"scenes":[{"nodes":[0,1]}])"));
  expectInputError([&] { load(d); }, d, {"light 4"});

  const std::string e = (dir / "camera.gltf").string();
  writeText(e, t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0},{"camera":2}],"scenes":[{"nodes":[0,1]}])"));
  expectInputError([&] { load(e); }, e, {"camera 2"});
}

TEST(GltfLoaderHostile, MissingPosition) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = "\"meshes\":[{\"name\":\"np\",\"primitives\":[{\"attributes\":{\"NORMAL\":" +
                           std::to_string(t.nrm) + "}}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
  const std::string p = (dir / "nopos.gltf").string();
  writeText(p, t.g.document(body));
  expectInputError([&] { load(p); }, p, {"POSITION"});
}

TEST(GltfLoaderHostile, ExternalBufferOutsideTheFolder) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  // A real buffer file outside the scene's folder: "not found" cannot be the reason.
  std::ofstream(dir / "outside.bin", std::ios::binary) << t.g.bin();
  fs::create_directories(dir / "scene" / "sub");
  const std::vector<std::string> uris = {"../outside.bin", "sub/../../outside.bin", (dir / "outside.bin").string(),
                                         "file://" + (dir / "outside.bin").string(), "%2E%2E/outside.bin",
                                         "../../../../../../../../../etc/passwd"};
  int i = 0;
  for (const std::string& uri : uris) {
    SCOPED_TRACE(uri);
    const std::string p = (dir / "scene" / ("s" + std::to_string(i++) + ".gltf")).string();
    writeText(p, t.g.document(body, uri));
    try {
      load(p);
      ADD_FAILURE() << "a buffer outside the folder was read: " << uri;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), p);
      const std::string msg = e.what();
      EXPECT_TRUE(msg.find("outside") != std::string::npos || msg.find("not allowed") != std::string::npos)
          << "the message does not say why: " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  // A link inside the folder that points out of it.
  std::error_code ec;
  fs::create_symlink(dir / "outside.bin", dir / "scene" / "link.bin", ec);
  if (!ec) {
    const std::string p = (dir / "scene" / "link.gltf").string();
    writeText(p, t.g.document(body, "link.bin"));
    expectInputError([&] { load(p); }, p, {"outside"});
  }
}

TEST(GltfLoaderHostile, ExternalBufferInsideTheFolderLoads) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  fs::create_directories(dir / "scene" / "data");
  std::ofstream(dir / "scene" / "data" / "tri data.bin", std::ios::binary) << t.g.bin();
  const std::string p = (dir / "scene" / "inside.gltf").string();
  writeText(p, t.g.document(body, "data/tri%20data.bin"));
  const auto s = load(p);
  EXPECT_EQ(s->triangles.size(), 1u);

  // With the sandbox turned off, a file next to the folder is allowed.
  std::ofstream(dir / "outside.bin", std::ios::binary) << t.g.bin();
  const std::string q = (dir / "scene" / "outside.gltf").string();
  writeText(q, t.g.document(body, "../outside.bin"));
  GltfLoadOptions open;
  open.sandboxExternalFiles = false;
  EXPECT_EQ(load(q, open)->triangles.size(), 1u);
  EXPECT_THROW(load(q), InputError);
}

TEST(GltfLoaderHostile, ExternalImageOutsideTheFolder) {
  const fs::path dir = scratch();
  OneTriangle t;
  // A 2x2 PNG, written once outside the scene's folder and once inside it.
  const std::vector<unsigned char> png = encodePng(2, 2, std::vector<float>(12, 0.5f), 0.0f);
  fs::create_directories(dir / "scene");
  for (const fs::path& p : {dir / "tex.png", dir / "scene" / "tex.png"})
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  auto doc = [&](const std::string& uri) {
    return t.g.document(t.mesh(",\"material\":0") + R"(,
"materials":[{"name":"textured","pbrMetallicRoughness":{"baseColorTexture":{"index":0},"metallicFactor":0}}],
"textures":[{"source":0}],"images":[{"uri":")" + uri + R"("}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])");
  };
  const std::string inside = (dir / "scene" / "inside.gltf").string();
  writeText(inside, doc("tex.png"));
  const auto s = load(inside);
  ASSERT_EQ(s->textures.size(), 1u);
  EXPECT_EQ(s->textures[0].width(), 2);
  EXPECT_EQ(s->materials[s->triangles[0].material].baseColorTexture.index, 0);

  const std::string outside = (dir / "scene" / "outside.gltf").string();
  writeText(outside, doc("../tex.png"));
  try {
    load(outside);
    ADD_FAILURE() << "an image outside the folder was read";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(outside), std::string::npos) << msg;
    EXPECT_NE(msg.find("outside"), std::string::npos) << "the message does not say why: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  const std::string missing = (dir / "scene" / "missing.gltf").string();
  writeText(missing, doc("nowhere.png"));
  try {
    load(missing);
    ADD_FAILURE() << "a missing image was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("nowhere.png"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
  }
}

// What the loader repairs, it says: a scene that renders differently from
// what its author wrote, without a word, is a bug hunt for them.
TEST(GltfLoaderHostile, RepairsComeWithAWarning) {
  const fs::path dir = scratch();
  std::vector<std::pair<std::string, std::string>> cases;  // body, the warning's words
  {
    MiniGltf g;  // seven indices: two triangles and one left over
    const int pos = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(1, 1, 0)});
    const int idx = g.indices({0, 1, 2, 1, 3, 2, 0});
    cases.push_back({g.document(R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) +
                                R"(},"indices":)" + std::to_string(idx) +
                                R"(}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"),
                     "not whole triangles"});
  }
  OneTriangle t;
  const std::string nodes = R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  cases.push_back({t.g.document(t.mesh() + nodes + R"(,"scene":7)"), "default scene 7"});
  cases.push_back({t.g.document(t.mesh(",\"material\":0") +
                                R"(,"materials":[{"name":"m","extras":{"phong":{"kd":[0.5],"ks":[0.1,0.1,0.1],"exponent":10}}}])" +
                                nodes),
                   "extras.phong kd"});
  cases.push_back({t.g.document(t.mesh(",\"material\":0") +
                                R"(,"materials":[{"name":"m","extras":{"phong":{"kd":[0.5,0.5,0.5],"ks":"red","exponent":10}}}])" +
                                nodes),
                   "extras.phong ks"});
  cases.push_back({t.g.document(t.mesh(",\"material\":0") +
                                R"(,"materials":[{"name":"m","extras":{"phong":{"kd":[0.5,0.5,0.5],"ks":[0,0,0],"exponent":"high"}}}])" +
                                nodes),
                   "exponent is not a number"});
  cases.push_back({t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0,"rotation":[0,0,0,0]}],"scenes":[{"nodes":[0]}])"),
                   "quaternion"});
  cases.push_back({t.g.document(t.mesh(",\"mode\":9") + nodes), "not a glTF mode"});
  cases.push_back({t.g.document("\"meshes\":[{\"name\":\"tri\",\"primitives\":[{\"attributes\":{\"POSITION\":" +
                                std::to_string(t.pos) + ",\"COLOR_1\":" + std::to_string(t.nrm) +
                                "},\"indices\":" + std::to_string(t.idx) + "}]}]" + nodes),
                   "vertex colours COLOR_1 are ignored"});
  {
    // A texture on a primitive without TEXCOORD_0 (OneTriangle has none).
    const std::vector<unsigned char> png = encodePng(2, 2, std::vector<float>(12, 0.5f), 0.0f);
    std::ofstream(dir / "tex.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
    cases.push_back({t.g.document(t.mesh(",\"material\":0") + R"(,
"materials":[{"name":"textured","pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],
"textures":[{"source":0}],"images":[{"uri":"tex.png"}])" + nodes),
                     "without TEXCOORD_0"});
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].second);
    const std::string p = (dir / ("case" + std::to_string(i) + ".gltf")).string();
    writeText(p, cases[i].first);
    const auto s = load(p);
    EXPECT_TRUE(anyWarningContains(*s, cases[i].second)) << allWarnings(*s);
  }
  // The repairs themselves are unchanged: the whole triangles are kept.
  const auto seven = load((dir / "case0.gltf").string());
  EXPECT_EQ(seven->triangles.size(), 2u);
  // A valid phong block gives no warning.
  const std::string ok = (dir / "ok.gltf").string();
  writeText(ok, t.g.document(t.mesh(",\"material\":0") +
                             R"(,"materials":[{"name":"m","extras":{"phong":{"kd":[0.5,0.5,0.5],"ks":[0.1,0.1,0.1],"exponent":10}}}])" +
                             nodes));
  EXPECT_TRUE(load(ok)->warnings.empty()) << allWarnings(*load(ok));
}

TEST(GltfLoaderHostile, MemoryLoadWithoutFolderRefusesExternalFiles) {
  OneTriangle t;
  const fs::path dir = scratch();
  std::ofstream(dir / "tri.bin", std::ios::binary) << t.g.bin();
  const std::string doc =
      t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])", (dir / "tri.bin").string());
  const std::vector<unsigned char> bytes(doc.begin(), doc.end());
  SceneBuilder builder;
  expectInputError([&] { loadGltfMemory(bytes, "", "upload.gltf", builder); }, "upload.gltf", {"not allowed"});
}

TEST(GltfLoaderHostile, MissingBufferFile) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string p = (dir / "nobuf.gltf").string();
  writeText(p, t.g.document(t.mesh() + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])", "gone.bin"));
  expectInputError([&] { load(p); }, p, {"gone.bin"});
}

TEST(GltfLoaderHostile, EmptyAndCorruptFiles) {
  const fs::path dir = scratch();
  const std::string e = (dir / "empty.glb").string();
  writeText(e, "");
  expectInputError([&] { load(e); }, e, {"empty"});
  const std::string j = (dir / "bad.gltf").string();
  writeText(j, "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
  expectInputError([&] { load(j); }, j, {"invalid glTF"});
  const std::string m = (dir / "missing.glb").string();
  expectInputError([&] { load(m); }, m, {});
}

TEST(GltfLoaderHostile, UnsupportedExtensionsWarn) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh(",\"material\":0") + R"(,
"extensionsUsed":["EXT_tessera_imaginary","KHR_materials_clearcoat"],
"materials":[{"name":"coated","extensions":{"KHR_materials_clearcoat":{"clearcoatFactor":1}},
              "occlusionTexture":{"index":0}, "alphaMode":"GLOSSY"}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const std::string p = (dir / "ext.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  EXPECT_EQ(s->triangles.size(), 1u);
  EXPECT_TRUE(anyWarningContains(*s, "EXT_tessera_imaginary")) << allWarnings(*s);
  EXPECT_TRUE(anyWarningContains(*s, "KHR_materials_clearcoat")) << allWarnings(*s);
  EXPECT_TRUE(anyWarningContains(*s, "coated")) << allWarnings(*s);
  EXPECT_TRUE(anyWarningContains(*s, "occlusionTexture")) << allWarnings(*s);
  EXPECT_TRUE(anyWarningContains(*s, "GLOSSY")) << allWarnings(*s);

  // Lines and points are skipped with a warning, not silently.
  OneTriangle l;
  const std::string lines = (dir / "lines.gltf").string();
  writeText(lines, l.g.document(l.mesh(",\"mode\":1") + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"));
  const auto ls = load(lines);
  EXPECT_TRUE(ls->triangles.empty());
  EXPECT_TRUE(anyWarningContains(*ls, "mode 1")) << allWarnings(*ls);
}

TEST(GltfLoaderHostile, RequiredUnsupportedExtension) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string p = (dir / "req.gltf").string();
  writeText(p, t.g.document(t.mesh() + R"(,"extensionsUsed":["EXT_tessera_imaginary"],
"extensionsRequired":["EXT_tessera_imaginary"],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"));
  expectInputError([&] { load(p); }, p, {"EXT_tessera_imaginary"});
}

// ------------------------------------------------------------------ lights, transforms, primitives

TEST(GltfLoaderFeatures, PunctualLightsFollowTheNodeHierarchy) {
  const fs::path dir = scratch();
  OneTriangle t;
  // Node 0: parent at (1,2,3), turned 90 degrees about +Y, scaled 2.
  //   Node 1: child at (1,0,0) with its own rotation: a point light.
  // Node 2: a spot light turned -90 degrees about X (so -Z points down).
  // Node 3: a directional light under a scaled parent (node 4).
  const std::string body = t.mesh() + R"(,
"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[
  {"name":"bulb","type":"point","color":[1.0,0.5,0.25],"intensity":40},
  {"name":"spot","type":"spot","intensity":10,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.5}},
  {"name":"sun","type":"directional","color":[1,1,1],"intensity":3},
  {"name":"ranged","type":"point","intensity":1,"range":5}]}},
"nodes":[
  {"name":"parent","translation":[1,2,3],"rotation":[0,0.70710678,0,0.70710678],"scale":[2,2,2],"children":[1]},
  {"name":"bulb node","translation":[1,0,0],"rotation":[0.70710678,0,0,0.70710678],
   "extensions":{"KHR_lights_punctual":{"light":0}}},
  {"name":"spot node","translation":[0,4,0],"rotation":[-0.70710678,0,0,0.70710678],
   "extensions":{"KHR_lights_punctual":{"light":1}}},
  {"name":"sun node","rotation":[-0.38268343,0,0,0.92387953],"extensions":{"KHR_lights_punctual":{"light":2}}},
  {"name":"scaled","scale":[3,0.5,7],"children":[3]},
  {"mesh":0},
  {"translation":[0,1,0],"extensions":{"KHR_lights_punctual":{"light":3}}}],
"scenes":[{"nodes":[0,2,4,5,6]}])";
  const std::string p = (dir / "lights.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  ASSERT_EQ(s->punctualLights.size(), 4u);
  std::map<std::string, const PunctualLight*> byName;
  for (const PunctualLight& l : s->punctualLights) byName[l.name] = &l;
  ASSERT_TRUE(byName.count("bulb") && byName.count("spot") && byName.count("sun") && byName.count("ranged"));

  const PunctualLight& bulb = *byName["bulb"];
  EXPECT_EQ(bulb.type, PunctualType::Point);
  // (1,2,3) + R_y(90) (2 * (1,0,0)) = (1,2,3) + (0,0,-2); the node's own rotation changes nothing.
  expectVecNear(bulb.position, vec3(1, 2, 1), 1e-5f, "point light position");
  // Candela and lux become W/sr and W/m^2 at 683 lm/W.
  expectColorNear(bulb.intensity, Color(40.0f, 20.0f, 10.0f) / 683.0f, 1e-6f, "point intensity = colour x intensity / 683");

  const PunctualLight& spot = *byName["spot"];
  EXPECT_EQ(spot.type, PunctualType::Spot);
  expectVecNear(spot.position, vec3(0, 4, 0), 1e-5f, "spot position");
  expectVecNear(spot.direction, vec3(0, -1, 0), 1e-5f, "spot direction");
  EXPECT_NEAR(spot.cosInner, std::cos(0.2f), 1e-6f);
  EXPECT_NEAR(spot.cosOuter, std::cos(0.5f), 1e-6f);
  expectColorNear(spot.intensity, Color(10.0f / 683.0f), 1e-7f, "spot intensity (default colour white)");

  const PunctualLight& sun = *byName["sun"];
  EXPECT_EQ(sun.type, PunctualType::Directional);
  // -45 degrees about X under scale (3, 0.5, 7): the direction is transformed and renormalised.
  const vec3 local(0.0f, -std::sin(0.785398163f), -std::cos(0.785398163f));
  expectVecNear(sun.direction, glm::normalize(vec3(3, 0.5f, 7) * local), 1e-5f, "directional direction");
  EXPECT_NEAR(glm::length(sun.direction), 1.0f, 1e-5f);
  expectColorNear(sun.intensity, Color(3.0f / 683.0f), 1e-7f, "directional: 3 lux = 3/683 W/m^2");

  EXPECT_TRUE(anyWarningContains(*s, "range")) << allWarnings(*s);

  // Files written in watts keep their numbers.
  GltfLoadOptions watts;
  watts.lightUnits = LightUnits::Watts;
  const auto w = load(p, watts);
  for (const PunctualLight& l : w->punctualLights)
    if (l.name == "bulb") expectColorNear(l.intensity, Color(40.0f, 20.0f, 10.0f), 1e-5f, "watts: as written");
}

// A spot wider than the hemisphere (or with its inner cone outside the outer)
// breaks the bounds the light tree culls by: it is clamped to the hemisphere
// and says so, and a valid spot is left as written.
TEST(GltfLoaderFeatures, SpotConesBeyondTheHemisphereAreClamped) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh() + R"(,
"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[
  {"name":"wide","type":"spot","intensity":10,"spot":{"innerConeAngle":0.5,"outerConeAngle":3.0}},
  {"name":"inverted","type":"spot","intensity":10,"spot":{"innerConeAngle":0.9,"outerConeAngle":0.4}}]}},
"nodes":[{"mesh":0},{"extensions":{"KHR_lights_punctual":{"light":0}}},{"extensions":{"KHR_lights_punctual":{"light":1}}}],
"scenes":[{"nodes":[0,1,2]}])";
  const std::string p = (dir / "wide_spot.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  ASSERT_EQ(s->punctualLights.size(), 2u);
  for (const PunctualLight& l : s->punctualLights) {
    EXPECT_GE(l.cosOuter, 0.0f) << l.name;
    EXPECT_GE(l.cosInner, l.cosOuter) << l.name;
  }
  EXPECT_EQ(s->punctualLights[0].cosOuter, 0.0f);
  EXPECT_NEAR(s->punctualLights[0].cosInner, std::cos(0.5f), 1e-6f);
  EXPECT_EQ(s->punctualLights[1].cosInner, s->punctualLights[1].cosOuter);
  EXPECT_TRUE(anyWarningContains(*s, "clamped")) << allWarnings(*s);
}

TEST(GltfLoaderFeatures, MeshTransformsFromTheHierarchy) {
  const fs::path dir = scratch();
  OneTriangle t;
  // A column-major matrix (translation 5,0,0) over a TRS child (scale 2).
  const std::string body = t.mesh() + R"(,
"nodes":[{"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 5,0,0,1],"children":[1]},{"scale":[2,2,2],"mesh":0}],
"scenes":[{"nodes":[0]}])";
  const std::string p = (dir / "xf.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  ASSERT_EQ(s->triangles.size(), 1u);
  const Triangle& tri = s->triangles[0];
  expectVecNear(s->positions[tri.v[0]], vec3(5, 0, 0), 1e-6f, "v0");
  expectVecNear(s->positions[tri.v[1]], vec3(7, 0, 0), 1e-6f, "v1");
  expectVecNear(s->positions[tri.v[2]], vec3(5, 2, 0), 1e-6f, "v2");
}

TEST(GltfLoaderFeatures, MirroredNodeKeepsTheFrontSide) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh() + R"(,
"nodes":[{"name":"mirror","scale":[-1,1,1],"mesh":0},
         {"name":"double mirror","scale":[-1,1,1],"children":[2]},
         {"scale":[1,-1,1],"translation":[0,0,5],"mesh":0},
         {"name":"plain","translation":[0,0,-5],"mesh":0}],
"scenes":[{"nodes":[0,1,3]}])";
  const std::string p = (dir / "mirror.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  ASSERT_EQ(s->triangles.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE("triangle " + std::to_string(i));
    // The geometric normal (counter-clockwise, the emitting side) still faces +Z ...
    EXPECT_NEAR(geometricNormal(*s, i).z, 1.0f, 1e-6f);
    // ... and so do the transformed shading normals.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s->normals[s->triangles[i].v[k]].z, 1.0f, 1e-6f);
    const SurfacePoint sp = s->surfacePoint(uint32_t(i), 0.25f, 0.25f);
    EXPECT_GT(sp.ng.z, 0.99f);
    EXPECT_GT(glm::dot(sp.ns, sp.ng), 0.99f);
  }
  // The mirrored triangle really is mirrored.
  float minX = 1e9f;
  for (int k = 0; k < 3; ++k) minX = std::min(minX, s->positions[s->triangles[0].v[k]].x);
  EXPECT_NEAR(minX, -1.0f, 1e-6f);
}

TEST(GltfLoaderFeatures, TriangleStripsAndFans) {
  const fs::path dir = scratch();
  MiniGltf g;
  const int strip = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(1, 1, 0), vec3(0, 2, 0)});
  const int fan = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(1, 1, 0), vec3(0, 1, 0), vec3(-1, 1, 0)});
  const int stripIdx = g.indices({0, 1, 2, 3, 4});
  const std::string body = "\"meshes\":[{\"name\":\"strip\",\"primitives\":[{\"attributes\":{\"POSITION\":" +
                           std::to_string(strip) + "},\"indices\":" + std::to_string(stripIdx) +
                           ",\"mode\":5}]},{\"name\":\"fan\",\"primitives\":[{\"attributes\":{\"POSITION\":" +
                           std::to_string(fan) + "},\"mode\":6}]},{\"name\":\"strip2\",\"primitives\":[{\"attributes\":{\"POSITION\":" +
                           std::to_string(strip) + "},\"mode\":5}]}],"
                           "\"nodes\":[{\"mesh\":0},{\"mesh\":1,\"translation\":[0,0,1]},{\"mesh\":2,\"translation\":[0,0,2]}],"
                           "\"scenes\":[{\"nodes\":[0,1,2]}]";
  const std::string p = (dir / "strips.gltf").string();
  writeText(p, g.document(body));
  const auto s = load(p);
  // 5 strip vertices -> 3 triangles (twice: indexed and not), 5 fan vertices -> 3.
  ASSERT_EQ(s->triangles.size(), 9u);
  for (size_t i = 0; i < s->triangles.size(); ++i)
    EXPECT_NEAR(geometricNormal(*s, i).z, 1.0f, 1e-6f) << "triangle " << i << " faces the wrong way";
  // Strip triangles are (0,1,2), (2,1,3), (2,3,4); fan (0,1,2), (0,2,3), (0,3,4).
  const auto& T = s->triangles;
  auto corner = [&](size_t tri, int k) { return s->positions[T[tri].v[k]]; };
  expectVecNear(corner(1, 2), vec3(1, 1, 0), 0, "strip triangle 1");
  expectVecNear(corner(2, 2), vec3(0, 2, 0), 0, "strip triangle 2");
  for (size_t f = 3; f < 6; ++f) expectVecNear(corner(f, 0), vec3(0, 0, 1), 0, "fan centre");
  EXPECT_TRUE(s->warnings.empty()) << allWarnings(*s);
}

// A camera node of zero scale has no view direction, and one at 3e38 cannot
// be framed: both are skipped with a warning (a NaN camera ray aborts
// Embree), and the default framing camera takes over.
TEST(GltfLoaderHostile, DegenerateCamerasAreSkipped) {
  const fs::path dir = scratch();
  const std::vector<std::string> nodes = {R"({"camera":0,"scale":[0,0,0]})", R"({"camera":0,"translation":[3e38,0,0]})",
                                          R"({"camera":0,"matrix":[0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0]})"};
  for (const std::string& node : nodes) {
    SCOPED_TRACE(node);
    OneTriangle t;
    const std::string body = t.mesh() + R"(,
"cameras":[{"type":"perspective","perspective":{"yfov":0.5,"znear":0.1}}],
"nodes":[{"mesh":0},)" + node + R"(],"scenes":[{"nodes":[0,1]}])";
    const std::string p = (dir / "cam.gltf").string();
    writeText(p, t.g.document(body));
    const auto s = load(p);
    EXPECT_FALSE(s->camera.has_value());
    EXPECT_TRUE(anyWarningContains(*s, "camera")) << allWarnings(*s);
    RenderSettings settings;
    settings.width = settings.height = 8;
    EXPECT_TRUE(cameraFor(*s, settings).isUsable());
  }
}

// Vertices past +-1e15 (here 3e38, finite) would make the scene's extent and
// its framing distance overflow: their triangles are dropped like triangles
// with a NaN vertex, and the bounds are those of the triangles kept.
TEST(GltfLoaderHostile, FarAwayTrianglesAndLightsAreDropped) {
  const fs::path dir = scratch();
  MiniGltf g;
  const int pos = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(3e38f, 0, 0), vec3(-3e38f, 1, 0)});
  const int idx = g.indices({0, 1, 2, 3, 4, 2});
  const std::string body = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) +
                           R"(},"indices":)" + std::to_string(idx) + R"(}]}],
"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[{"name":"far","type":"point","intensity":1}]}},
"nodes":[{"mesh":0},{"translation":[1e20,0,0],"extensions":{"KHR_lights_punctual":{"light":0}}}],
"scenes":[{"nodes":[0,1]}])";
  const std::string p = (dir / "far.gltf").string();
  writeText(p, g.document(body));
  const auto s = load(p);
  EXPECT_EQ(s->triangles.size(), 1u);
  EXPECT_TRUE(anyWarningContains(*s, "1 triangle(s)")) << allWarnings(*s);
  EXPECT_TRUE(s->punctualLights.empty());
  EXPECT_TRUE(anyWarningContains(*s, "light 'far'")) << allWarnings(*s);
  expectVecNear(s->boundsMin(), vec3(0, 0, 0), 0.0f, "bounds min");
  expectVecNear(s->boundsMax(), vec3(1, 1, 0), 0.0f, "bounds max");
  RenderSettings settings;
  settings.width = settings.height = 8;
  EXPECT_TRUE(cameraFor(*s, settings).isUsable());
}

TEST(GltfLoaderHostile, AGlbOfAnotherContainerVersion) {
  const fs::path dir = scratch();
  std::ifstream in(generated("cornell.glb"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 12u);
  bytes[4] = 1;  // the little-endian version field, 2 in a glTF 2.0 GLB
  const std::string p = (dir / "version1.glb").string();
  writeText(p, bytes);
  expectInputError([&] { load(p); }, p, {"version 1"});
}

// 3000 nodes instancing one mesh of 30000 triangles: a 0.5 MB file asking for
// 9e7 triangles (some 13 GB). Refused from the accessors' declared counts,
// before any mesh is expanded.
TEST(GltfLoaderHostile, InstancingPastTheTriangleLimitIsRefused) {
  const fs::path dir = scratch();
  MiniGltf g;
  const int pos = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)});
  std::vector<uint32_t> indices;
  for (int i = 0; i < 30000; ++i) indices.insert(indices.end(), {0, 1, 2});
  const int idx = g.indices(indices);
  std::string nodes, roots;
  for (int i = 0; i < 3000; ++i) {
    nodes += std::string(i ? "," : "") + "{\"mesh\":0}";
    roots += std::string(i ? "," : "") + std::to_string(i);
  }
  const std::string body = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) +
                           R"(},"indices":)" + std::to_string(idx) + R"(}]}],"nodes":[)" + nodes +
                           R"(],"scenes":[{"nodes":[)" + roots + "]}]";
  const std::string p = (dir / "instanced.gltf").string();
  writeText(p, g.document(body));
  expectInputError([&] { load(p); }, p, {"90000000 triangles", "at most"});
}

TEST(GltfLoaderHostile, ADirectoryIsNotAScene) {
  const fs::path dir = scratch();
  expectInputError([&] { load(dir.string()); }, dir.string(), {"directory"});
}

TEST(GltfLoaderFeatures, FirstCameraOfTheDefaultScene) {
  const fs::path dir = scratch();
  OneTriangle t;
  const std::string body = t.mesh() + R"(,
"cameras":[{"type":"perspective","perspective":{"yfov":0.5,"znear":0.1}},
           {"type":"perspective","perspective":{"yfov":1.0,"znear":0.1}},
           {"type":"orthographic","orthographic":{"xmag":1,"ymag":1,"znear":0.1,"zfar":10}}],
"nodes":[{"mesh":0},{"camera":0,"translation":[9,9,9]},{"camera":1,"translation":[0,0,4]},{"camera":2}],
"scenes":[{"nodes":[0,1]},{"nodes":[3,0,2,1]}],"scene":1)";
  const std::string p = (dir / "cams.gltf").string();
  writeText(p, t.g.document(body));
  const auto s = load(p);
  ASSERT_TRUE(s->camera.has_value());
  // Scene 1: the orthographic camera is skipped with a warning, then camera 1.
  EXPECT_NEAR(s->camera->yfov, 1.0f, 1e-6f);
  expectVecNear(s->camera->position, vec3(0, 0, 4), 1e-6f, "camera position");
  EXPECT_TRUE(anyWarningContains(*s, "orthographic")) << allWarnings(*s);
}

// ------------------------------------------------------------------ outside data (../shared/data)

class GltfLoaderOutsideData : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string dir = envOr("TESSERA_SHARED_DATA");
    if (dir.empty()) dir = envOr("TESSERA_SOURCE_DIR", ".") + "/../shared/data";
    std::error_code ec;
    if (!fs::is_directory(fs::path(dir) / "scenes", ec)) {
      const std::string msg = "NOTE: ../shared/data not found (" + dir + "); outside-data tests skipped";
      std::cout << msg << std::endl;
      GTEST_SKIP() << msg;
    }
    root_ = dir;
  }
  std::string scenePath(const std::string& rel) const { return (root_ / "scenes" / rel).string(); }
  std::unique_ptr<Scene> loadScene(const std::string& rel) const {
    const std::string p = scenePath(rel);
    if (!fs::exists(p)) {
      ADD_FAILURE() << "SOURCES.md lists " << p << " but it is missing";
      return nullptr;
    }
    return load(p);
  }
  fs::path root_;
};

TEST_F(GltfLoaderOutsideData, CornellBoxBevy) {
  const auto s = loadScene("CornellBox-bevy/CornellBox.glb");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 36u);
  EXPECT_EQ(s->emissiveTriangleCount(), 2u);
  EXPECT_FALSE(s->camera.has_value());
  size_t used = 0;
  std::set<uint32_t> usedMaterials;
  for (const Triangle& t : s->triangles) usedMaterials.insert(t.material);
  for (uint32_t m : usedMaterials) {
    ++used;
    EXPECT_TRUE(s->materials[m].doubleSided) << s->materials[m].name;
  }
  EXPECT_EQ(used, 5u);
  for (size_t t = 0; t < s->triangles.size(); ++t) {
    const Material& m = s->materials[s->triangles[t].material];
    if (!m.isEmissive()) continue;
    // emissiveFactor [1,1,1] x strength 100, a quad just under the ceiling facing down.
    expectColorNear(m.emission, Color(100.0f), 1e-3f, "light emission");
    EXPECT_NEAR(geometricNormal(*s, t).y, -1.0f, 1e-4f);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s->positions[s->triangles[t].v[k]].y, 547.9f, 0.5f);
  }
  // Millimetre units: about 555 on a side.
  EXPECT_NEAR(s->boundsMax().y - s->boundsMin().y, 555.0f, 15.0f);
}

TEST_F(GltfLoaderOutsideData, CornellBoxVinc3r) {
  const auto s = loadScene("cornellBox-Vinc3r/cornellBox-2.80-Eevee-gltf.gltf");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 4410u);
  EXPECT_FALSE(s->camera.has_value());
  const Material* light = materialNamed(*s, "light.000");
  ASSERT_NE(light, nullptr);
  expectColorNear(light->emission, Color(1.0f), 1e-6f, "light.000 emission");
  EXPECT_FALSE(light->doubleSided);
  EXPECT_EQ(s->emissiveTriangleCount(), 10u);
  for (size_t t = 0; t < s->triangles.size(); ++t) {
    if (!s->materials[s->triangles[t].material].isEmissive()) continue;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s->positions[s->triangles[t].v[k]].y, 3.0f, 0.2f);
  }
  size_t textured = 0, named = 0;
  for (const Material& m : s->materials) {
    if (m.baseColorTexture.index >= 0) ++textured;
    if (m.name != "default") ++named;
    EXPECT_FALSE(m.doubleSided) << m.name;
  }
  EXPECT_EQ(textured, 2u);
  EXPECT_EQ(named, 13u);
  EXPECT_GE(s->textures.size(), 1u);
}

TEST_F(GltfLoaderOutsideData, CubesPointLight) {
  const auto s = loadScene("Cubes-bevy/Cubes.glb");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 36u);
  EXPECT_EQ(s->emissiveTriangleCount(), 0u);
  EXPECT_FALSE(s->camera.has_value());
  ASSERT_EQ(s->punctualLights.size(), 1u);
  const PunctualLight& l = s->punctualLights[0];
  EXPECT_EQ(l.type, PunctualType::Point);
  expectVecNear(l.position, vec3(-0.52f, 3.77f, -0.83f), 0.01f, "point light position (rotation ignored)");
  // 79.577 cd at 683 lm/W (CONTRACT: photometric units).
  expectColorNear(l.intensity, Color(79.577f / 683.0f), 1e-5f, "point light intensity");
}

TEST_F(GltfLoaderOutsideData, BoxAndBoxTextured) {
  const auto box = loadScene("Box/glTF-Binary/Box.glb");
  ASSERT_TRUE(box);
  EXPECT_EQ(box->triangles.size(), 12u);
  // The Z-up box turned to Y-up is still the unit cube around the origin.
  expectVecNear(box->boundsMin(), vec3(-0.5f), 1e-5f, "Box bounds min");
  expectVecNear(box->boundsMax(), vec3(0.5f), 1e-5f, "Box bounds max");

  const auto tex = loadScene("BoxTextured/glTF/BoxTextured.gltf");
  ASSERT_TRUE(tex);
  EXPECT_EQ(tex->triangles.size(), 12u);
  ASSERT_EQ(tex->textures.size(), 1u);
  EXPECT_EQ(tex->textures[0].width(), 256);
  EXPECT_EQ(tex->textures[0].height(), 256);
  bool textured = false;
  for (const Material& m : tex->materials) textured = textured || m.baseColorTexture.index == 0;
  EXPECT_TRUE(textured);
  // Texture coordinates up to (6, 1) are kept (REPEAT wraps them at lookup).
  float maxU = 0.0f;
  for (const vec2& uv : tex->uvs) maxU = std::max(maxU, uv.x);
  EXPECT_NEAR(maxU, 6.0f, 1e-4f);
}

TEST_F(GltfLoaderOutsideData, DuckHasACamera) {
  const auto s = loadScene("Duck/glTF-Binary/Duck.glb");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 4212u);
  ASSERT_TRUE(s->camera.has_value());
  EXPECT_GT(s->camera->yfov, 0.0f);
  EXPECT_LT(s->camera->yfov, kPi);
  ASSERT_EQ(s->textures.size(), 1u);
  EXPECT_EQ(s->textures[0].width(), 512);
  // The mesh is in centimetre-like units (about 160 tall) under a root node
  // scaled by 0.01, so in the world the duck is about 1.6 tall ...
  EXPECT_GT(s->boundsMax().y - s->boundsMin().y, 1.0f);
  EXPECT_LT(s->boundsMax().y - s->boundsMin().y, 2.5f);
  // ... and the camera, a child of the same root, sits at 0.01 x (400.1, 463.3, -431.1)
  // looking at the duck, whatever the scale of its matrix.
  expectVecNear(s->camera->position, vec3(4.00113f, 4.63264f, -4.31078f), 1e-3f, "Duck camera position");
  EXPECT_NEAR(glm::length(s->camera->forward), 1.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(s->camera->forward, s->camera->up), 0.0f, 1e-5f);
  const vec3 centre = 0.5f * (s->boundsMin() + s->boundsMax());
  EXPECT_GT(glm::dot(s->camera->forward, glm::normalize(centre - s->camera->position)), 0.95f);
}

TEST_F(GltfLoaderOutsideData, EmissiveStrengthTestGltfAndGlbAgree) {
  const auto a = loadScene("EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf");
  const auto b = loadScene("EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->triangles.size(), 90u);
  ASSERT_EQ(a->triangles.size(), b->triangles.size());
  EXPECT_EQ(triangleSoup(*a), triangleSoup(*b));
  EXPECT_EQ(a->normals, b->normals);
  EXPECT_EQ(a->uvs, b->uvs);
  ASSERT_EQ(a->materials.size(), b->materials.size());
  for (size_t i = 0; i < a->materials.size(); ++i) {
    EXPECT_EQ(a->materials[i].name, b->materials[i].name);
    EXPECT_EQ(a->materials[i].emission, b->materials[i].emission);
    EXPECT_EQ(a->materials[i].kdFactor, b->materials[i].kdFactor);
    EXPECT_EQ(a->materials[i].doubleSided, b->materials[i].doubleSided);
    EXPECT_EQ(a->materials[i].baseColorTexture.index >= 0, b->materials[i].baseColorTexture.index >= 0);
  }
  for (size_t t = 0; t < a->triangles.size(); ++t) EXPECT_EQ(a->triangles[t].material, b->triangles[t].material);
  // Five emitters [0.1, 0.5, 0.9] x 1, 2, 4, 8, 16.
  std::set<float> strengths;
  for (const Material& m : a->materials)
    if (m.isEmissive()) {
      const float k = m.emission.b / 0.9f;
      EXPECT_NEAR(m.emission.r, 0.1f * k, 1e-4f * k) << m.name;
      EXPECT_NEAR(m.emission.g, 0.5f * k, 1e-4f * k) << m.name;
      strengths.insert(std::round(k * 1000.0f) / 1000.0f);
    }
  EXPECT_EQ(strengths, (std::set<float>{1.0f, 2.0f, 4.0f, 8.0f, 16.0f}));
  for (const Material& m : a->materials) EXPECT_FALSE(m.doubleSided) << m.name;
}

TEST_F(GltfLoaderOutsideData, LightsPunctualLamp) {
  const auto s = loadScene("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 6000u);
  EXPECT_FALSE(s->camera.has_value());
  ASSERT_EQ(s->punctualLights.size(), 5u);
  // Intensity (cd) x colour, per light name (SOURCES.md: 15, 1.5, 80, 80 and 180 cd).
  const std::map<std::string, Color> expected = {
      {"Point", 15.0f * Color(1.0f, 0.631875f, 0.2390998f)},
      {"Point.002", Color(1.5f)},
      {"Point.003", 80.0f * Color(0.2122308f, 0.5906190f, 0.5583405f)},
      {"Point.001", 80.0f * Color(0.2122308f, 0.5906190f, 0.5583405f)},
      {"Point.004", 180.0f * Color(1.0f, 0.6278365f, 0.5012404f)}};
  std::set<std::string> seen;
  for (const PunctualLight& l : s->punctualLights) {
    EXPECT_EQ(l.type, PunctualType::Point) << l.name;
    seen.insert(l.name);
    auto it = expected.find(l.name);
    ASSERT_NE(it, expected.end()) << "unexpected light " << l.name;
    expectColorNear(l.intensity, it->second / 683.0f, 2e-6f, "intensity of " + l.name + " (cd at 683 lm/W)");
  }
  EXPECT_EQ(seen.size(), 5u);
  // The light named "Point" hangs from "Point_Orientation", whose matrix puts it at
  // (0.0462, 0.9078, 0.0067); the matrix's rotation does not move a point light.
  bool found = false;
  for (const PunctualLight& l : s->punctualLights)
    if (l.name == "Point") {
      found = true;
      expectVecNear(l.position, vec3(0.04622f, 0.90780f, 0.00670f), 1e-4f, "light 'Point'");
    }
  EXPECT_TRUE(found);
  // The lamp's shade uses KHR_materials_transmission, which is read (no
  // warning names it), but with a transmissionTexture (ignored, with a
  // warning) and metallicFactor 1 (its metallicRoughnessTexture ignored),
  // so metal covers the transmission: no glass.
  EXPECT_FALSE(anyWarningContains(*s, "KHR_materials_transmission")) << allWarnings(*s);
  EXPECT_TRUE(anyWarningContains(*s, "transmissionTexture is ignored")) << allWarnings(*s);
  // An emissiveTexture with emissiveFactor [1,1,1].
  bool emissiveTextured = false;
  for (const Material& m : s->materials) emissiveTextured = emissiveTextured || m.emissionTexture.index >= 0;
  EXPECT_TRUE(emissiveTextured);
  // About 1.9 m tall, in metres.
  EXPECT_GT(s->boundsMax().y - s->boundsMin().y, 1.0f);
  EXPECT_LT(s->boundsMax().y - s->boundsMin().y, 5.0f);
}

TEST_F(GltfLoaderOutsideData, TextureCoordinateTest) {
  const auto s = loadScene("TextureCoordinateTest/glTF-Binary/TextureCoordinateTest.glb");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 10u);
  EXPECT_GE(s->textures.size(), 1u);
}

TEST_F(GltfLoaderOutsideData, EmissionStrengthBlenderIo) {
  const auto s = loadScene("14_emission_strength-blenderio/14_emission_strength.gltf");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->triangles.size(), 17280u);
  EXPECT_TRUE(anyWarningContains(*s, "KHR_materials_pbrSpecularGlossiness")) << allWarnings(*s);
  const Material* gray = materialNamed(*s, "pbrEmissiveGrayStrength");
  ASSERT_NE(gray, nullptr);
  expectColorNear(gray->emission, Color(4.5f), 1e-4f, "0.9 x strength 5");
  const Material* plain = materialNamed(*s, "pbrEmissive");
  ASSERT_NE(plain, nullptr);
  expectColorNear(plain->emission, Color(0.9f, 0.8f, 0.7f), 1e-5f, "no strength extension");
  const Material* textured = materialNamed(*s, "pbrEmissiveStrengthTexture");
  ASSERT_NE(textured, nullptr);
  EXPECT_GE(textured->emissionTexture.index, 0);
}

TEST_F(GltfLoaderOutsideData, EverySceneInSourcesLoads) {
  // Every .glb / .gltf that SOURCES.md names (in `backticks`) is present
  // under scenes/ and loads, and so does any other scene file there.
  std::ifstream in(root_ / "SOURCES.md");
  ASSERT_TRUE(in) << "SOURCES.md missing";
  std::map<std::string, std::vector<std::string>> byFilename;  // file name -> paths under scenes/
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root_ / "scenes")) {
    const std::string ext = e.path().extension().string();
    if (ext != ".glb" && ext != ".gltf") continue;
    const std::string rel = fs::relative(e.path(), root_ / "scenes").string();
    byFilename[e.path().filename().string()].push_back(rel);
    files.insert(rel);
  }
  std::string line;
  size_t listed = 0;
  while (std::getline(in, line)) {
    for (size_t open = line.find('`'); open != std::string::npos; open = line.find('`', open + 1)) {
      const size_t close = line.find('`', open + 1);
      if (close == std::string::npos) break;
      const std::string token = line.substr(open + 1, close - open - 1);
      open = close;
      // File entries read "`path` 10,212 B, blob ..." (or "`path`, 10,212 B"); other
      // backticked names are mentions (e.g. where else a blob lives).
      size_t after = close + 1;
      if (after < line.size() && line[after] == ',') ++after;
      if (!(after + 1 < line.size() && line[after] == ' ' && std::isdigit((unsigned char)line[after + 1]))) continue;
      const std::string ext = fs::path(token).extension().string();
      if (ext != ".glb" && ext != ".gltf") continue;
      ++listed;
      EXPECT_TRUE(byFilename.count(fs::path(token).filename().string()))
          << "SOURCES.md names " << token << " but scenes/ has no such file";
    }
  }
  EXPECT_GE(listed, 11u);
  EXPECT_GE(files.size(), 11u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    try {
      const auto s = load(scenePath(f));
      EXPECT_GT(s->triangles.size(), 0u);
      const size_t n = s->positions.size();
      EXPECT_EQ(s->normals.size(), n);
      EXPECT_EQ(s->uvs.size(), n);
      for (const vec3& p : s->positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    } catch (const std::exception& e) {
      ADD_FAILURE() << f << ": " << e.what();
    }
  }
}

// The Khronos feature models (SOURCES.md): each loads without refusal,
// models what it tests, says nothing about it being unsupported, and renders
// finite under a uniform sky.
TEST_F(GltfLoaderOutsideData, KhronosFeatureModelsAreModelledAndRenderFinite) {
  struct Model {
    const char* path;
    std::function<void(const Scene&)> check;
  };
  const auto anyMaterial = [](const Scene& s, const std::function<bool(const Material&)>& f) {
    return std::any_of(s.materials.begin(), s.materials.end(), f);
  };
  const std::vector<Model> models = {
      {"NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
       [&](const Scene& s) {
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.normalTexture.used(); }));
         EXPECT_EQ(s.tangents.size(), s.positions.size()) << "generated: the file has no TANGENT";
       }},
      {"NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
       [&](const Scene& s) {
         EXPECT_EQ(s.tangents.size(), s.positions.size());
         EXPECT_TRUE(std::any_of(s.tangents.begin(), s.tangents.end(), [](const vec4& t) { return t.w < 0.0f; }))
             << "mirrored uvs: some frames are left-handed";
       }},
      {"AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb",
       [&](const Scene& s) {
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.alphaMode == AlphaMode::Mask; }));
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.alphaMode == AlphaMode::Blend; }));
       }},
      {"VertexColorTest/glTF-Binary/VertexColorTest.glb",
       [&](const Scene& s) { EXPECT_EQ(s.colors.size(), s.positions.size()); }},
      {"TextureTransformTest/glTF/TextureTransformTest.gltf",
       [&](const Scene& s) {
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.baseColorTexture.transformed; }));
       }},
      {"TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb", [&](const Scene& s) { EXPECT_FALSE(s.textures.empty()); }},
      {"SimpleInstancing/glTF-Binary/SimpleInstancing.glb",
       [&](const Scene& s) { EXPECT_EQ(s.triangles.size(), 125u * 12u) << "125 instances of a 12-triangle cube"; }},
      {"SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf",
       [&](const Scene& s) {
         // The sparse list lifts three vertices of the flat strip (its min/max say y up to 4).
         EXPECT_NEAR(s.boundsMax().y, 4.0f, 1e-5f);
       }},
      {"TransmissionTest/glTF-Binary/TransmissionTest.glb", [&](const Scene& s) { EXPECT_GT(s.triangles.size(), 0u); }},
      {"LightsPunctualLamp/glTF/LightsPunctualLamp.gltf",
       [&](const Scene& s) {
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.metallicRoughnessTexture.used(); }));
         EXPECT_TRUE(anyMaterial(s, [](const Material& m) { return m.normalTexture.used(); }));
       }},
  };
  for (const Model& m : models) {
    SCOPED_TRACE(m.path);
    const std::string p = scenePath(m.path);
    if (!fs::exists(p)) {
      ADD_FAILURE() << "SOURCES.md lists " << p << " but it is missing";
      continue;
    }
    SceneBuilder builder;
    loadGltfFile(p, builder);
    builder.setEnvironment(Environment::constant(Color(1.0f)));
    const auto s = builder.build();
    m.check(*s);
    for (const std::string& w : s->warnings) {
      for (const char* feature : {"TEXCOORD", "normalTexture", "metallicRoughness", "alphaMode", "COLOR_0",
                                  "KHR_texture_transform", "EXT_mesh_gpu_instancing", "sparse"})
        EXPECT_EQ(w.find(feature), std::string::npos) << "a warning about a modelled feature: " << w;
    }
    RenderSettings settings;
    settings.width = settings.height = 16;
    settings.spp = 2;
    PathCounters counters;
    const Film film = renderImage(*s, settings, 16, 1, {}, &counters);
    const std::vector<float> mean = film.mean();
    EXPECT_EQ(film.nonFinite(), 0u) << "no sample may be NaN or infinite";
    EXPECT_TRUE(std::all_of(mean.begin(), mean.end(), [](float v) { return std::isfinite(v) && v >= 0.0f; }));
    EXPECT_TRUE(std::any_of(mean.begin(), mean.end(), [](float v) { return v > 0.0f; }));
  }
}

TEST_F(GltfLoaderOutsideData, EveryProbeLoadsAsAnEnvironment) {
  size_t probes = 0;
  for (const auto& e : fs::directory_iterator(root_ / "probes")) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".hdr" && ext != ".exr" && ext != ".pfm") continue;
    ++probes;
    const std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    try {
      const Environment env = Environment::load(e.path().string(), EnvironmentOptions{});
      EXPECT_GT(env.integratedLuminance(), 0.0f);
      if (name == "spiaggia_di_mondello_angular_512.hdr") {
        EXPECT_EQ(env.mapping(), ProbeMapping::Angular);
        EXPECT_EQ(env.width(), 512);
        EXPECT_EQ(env.height(), 512);
      } else {
        // The others are 2:1 lat-long maps (1024 x 512).
        EXPECT_EQ(env.mapping(), ProbeMapping::LatLong);
        EXPECT_EQ(env.width(), 1024);
        EXPECT_EQ(env.height(), 512);
      }
      // Importance sampling works on real content: the pdf it reports matches pdf().
      for (float u : {0.1f, 0.5f, 0.9f}) {
        const auto smp = env.sample(vec2(u, 1.0f - u));
        if (!smp) continue;
        EXPECT_NEAR(smp->pdf, env.pdf(smp->direction), 1e-3f * smp->pdf);
      }
    } catch (const std::exception& ex) {
      ADD_FAILURE() << name << ": " << ex.what();
    }
  }
  EXPECT_GE(probes, 4u);
}

}  // namespace
}  // namespace tessera
