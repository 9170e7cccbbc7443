// The glTF features real exports use, read by the loader from small files
// written here (mini_gltf.h), each checked against what the spec says:
// photometric punctual lights, COLOR_0 in every encoding, sparse accessors,
// EXT_mesh_gpu_instancing, KHR_texture_transform (also when required),
// texture sets, alpha modes, metallic-roughness and normal textures, and the
// framing camera of a file without one.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <functional>

#include "mini_gltf.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/image_write.h"
#include "render/render.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const char* tmp = std::getenv("TESSERA_TEST_TMP");
  fs::path dir = fs::path(tmp && *tmp ? tmp : fs::temp_directory_path().string()) / "gltf_extensions" /
                 (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::unique_ptr<Scene> loadText(const fs::path& p, const std::string& text, const GltfLoadOptions& options = {}) {
  std::ofstream(p, std::ios::binary) << text;
  SceneBuilder builder;
  loadGltfFile(p.string(), builder, options);
  return builder.build();
}

std::string allWarnings(const Scene& s) {
  std::string all;
  for (const std::string& w : s.warnings) all += "  " + w + "\n";
  return all;
}

void expectRefused(const std::function<void()>& f, const std::string& words) {
  try {
    f();
    ADD_FAILURE() << "accepted; expected an InputError with '" << words << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

const char* kNodes = R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";

// A 2x2 square in z = 0 facing +Z, with uvs, under a camera looking down at it.
struct Square {
  MiniGltf g;
  int pos, nrm, uv, idx;
  Square() {
    pos = g.positions({vec3(-1, -1, 0), vec3(1, -1, 0), vec3(1, 1, 0), vec3(-1, 1, 0)});
    nrm = g.vec3s({vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1)});
    const float uvs[] = {0, 1, 1, 1, 1, 0, 0, 0};
    const int view = g.addView(uvs, sizeof uvs);
    uv = g.addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"}");
    idx = g.indices({0, 1, 2, 0, 2, 3});
  }
  std::string mesh(const std::string& extraAttributes = "", const std::string& extraPrimitive = "") const {
    return "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) + ",\"NORMAL\":" +
           std::to_string(nrm) + ",\"TEXCOORD_0\":" + std::to_string(uv) + extraAttributes + "},\"indices\":" +
           std::to_string(idx) + extraPrimitive + "}]}]";
  }
};

TEST(GltfPunctualUnits, ASunOf683LuxOnAnAlbedoHalfPlaneIsHalfOverPi) {
  // The sun shines along its node's -Z, straight down onto the plane facing
  // +Z; the camera looks down at it. 683 lux = 1 W/m^2, so L = 0.5 / pi.
  Square sq;
  const std::string body = sq.mesh("", ",\"material\":0") + R"(,
"materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"metallicFactor":0,"roughnessFactor":1}}],
"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[{"type":"directional","intensity":683}]}},
"cameras":[{"type":"perspective","perspective":{"yfov":0.3,"znear":0.01}}],
"nodes":[{"mesh":0},{"camera":0,"translation":[0,0,3]},{"extensions":{"KHR_lights_punctual":{"light":0}}}],
"scenes":[{"nodes":[0,1,2]}])";
  const fs::path dir = scratch();
  for (const LightUnits units : {LightUnits::Photometric, LightUnits::Watts}) {
    GltfLoadOptions options;
    options.lightUnits = units;
    const auto scene = loadText(dir / "sun.gltf", sq.g.document(body), options);
    RenderSettings s;
    s.width = s.height = 4;
    s.spp = 2;
    s.integrator.strategy = Strategy::Light;
    const float expected = (units == LightUnits::Photometric ? 1.0f : 683.0f) * 0.5f / kPi;
    for (float v : renderImage(*scene, s, 4, 1).mean()) EXPECT_NEAR(v, expected, expected * 1e-5f);
  }
}

TEST(GltfVertexColor, EveryEncodingMultipliesTheBaseColour) {
  // COLOR_0 as float VEC3, normalised unsigned byte VEC4 and normalised
  // unsigned short VEC4: the same colour (0.2, 0.4, 0.6) up to quantisation.
  const fs::path dir = scratch();
  struct Case {
    const char* what;
    int componentType;
    const char* type;
    float tolerance;
  };
  for (const Case& c : {Case{"float VEC3", 5126, "VEC3", 1e-6f}, Case{"ubyte VEC4", 5121, "VEC4", 0.5f / 255},
                        Case{"ushort VEC4", 5123, "VEC4", 0.5f / 65535}}) {
    Square sq;
    const int n = c.type[3] == '3' ? 3 : 4;
    std::vector<unsigned char> bytes;
    for (int v = 0; v < 4; ++v)
      for (int k = 0; k < n; ++k) {
        const float x = k == 3 ? 1.0f : 0.2f * float(k + 1);
        if (c.componentType == 5126) {
          const unsigned char* b = reinterpret_cast<const unsigned char*>(&x);
          bytes.insert(bytes.end(), b, b + 4);
        } else if (c.componentType == 5121) {
          bytes.push_back((unsigned char)std::lround(x * 255));
        } else {
          const uint16_t u = uint16_t(std::lround(x * 65535));
          bytes.push_back((unsigned char)(u & 255));
          bytes.push_back((unsigned char)(u >> 8));
        }
      }
    const int view = sq.g.addView(bytes.data(), bytes.size());
    const int acc = sq.g.addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":" +
                                     std::to_string(c.componentType) + ",\"normalized\":" +
                                     (c.componentType == 5126 ? "false" : "true") + ",\"count\":4,\"type\":\"" + c.type + "\"}");
    const auto scene = loadText(dir / "color.gltf",
                                sq.g.document(sq.mesh(",\"COLOR_0\":" + std::to_string(acc), ",\"material\":0") + R"(,
"materials":[{"pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":1}}])" + kNodes));
    const PhongBrdf brdf = scene->brdfAt(scene->surfacePoint(0, 0.3f, 0.3f));
    EXPECT_NEAR(brdf.kd.r, 0.2f, c.tolerance) << c.what;
    EXPECT_NEAR(brdf.kd.g, 0.4f, c.tolerance) << c.what;
    EXPECT_NEAR(brdf.kd.b, 0.6f, c.tolerance) << c.what;
    EXPECT_TRUE(scene->warnings.empty()) << allWarnings(*scene);
  }
}

TEST(GltfVertexColor, UnderAUniformProbeTheImageIsTheColour) {
  // A white Lambertian plane under a uniform environment of radiance 1 (no
  // other geometry): every BRDF-sampled path returns kd exactly.
  Square sq;
  const float rgb[] = {0.25f, 0.5f, 0.75f, 0.25f, 0.5f, 0.75f, 0.25f, 0.5f, 0.75f, 0.25f, 0.5f, 0.75f};
  const int view = sq.g.addView(rgb, sizeof rgb);
  const int acc = sq.g.addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}");
  const std::string body = sq.mesh(",\"COLOR_0\":" + std::to_string(acc), ",\"material\":0") + R"(,
"materials":[{"pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":1}}],
"cameras":[{"type":"perspective","perspective":{"yfov":0.3,"znear":0.01}}],
"nodes":[{"mesh":0},{"camera":0,"translation":[0,0,3]}],"scenes":[{"nodes":[0,1]}])";
  const fs::path file = scratch() / "c.gltf";
  std::ofstream(file) << sq.g.document(body);
  SceneBuilder builder;
  loadGltfFile(file.string(), builder);
  builder.setEnvironment(Environment::constant(Color(1.0f)));
  const auto scene = builder.build();
  RenderSettings s;
  s.width = s.height = 4;
  s.spp = 8;
  s.integrator.strategy = Strategy::Bsdf;
  const std::vector<float> m = renderImage(*scene, s, 4, 1).mean();
  for (size_t i = 0; i < m.size(); i += 3) {
    EXPECT_NEAR(m[i], 0.25f, 1e-6f);
    EXPECT_NEAR(m[i + 1], 0.5f, 1e-6f);
    EXPECT_NEAR(m[i + 2], 0.75f, 1e-6f);
  }
}

TEST(GltfSparseAccessor, ReplacesTheListedElements) {
  // A base of 4 positions, two of them replaced; and one with no bufferView (zeros plus the list).
  MiniGltf g;
  const int base = g.positions({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(1, 1, 0)});
  const uint16_t which[] = {1, 3};
  const int indexView = g.addView(which, sizeof which);
  const float values[] = {5, 0, 0, 5, 5, 0};
  const int valueView = g.addView(values, sizeof values);
  const std::string sparse = ",\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":" + std::to_string(indexView) +
                             ",\"componentType\":5123},\"values\":{\"bufferView\":" + std::to_string(valueView) + "}}";
  (void)base;
  const int withBase = g.addAccessor("{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[5,5,0]" + sparse + "}");
  const int zeros = g.addAccessor("{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[5,5,0]" + sparse + "}");
  const int idx = g.indices({0, 1, 3, 0, 3, 2});
  const fs::path dir = scratch();
  for (const int acc : {withBase, zeros}) {
    const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(acc) +
                             "},\"indices\":" + std::to_string(idx) + "}]}]" + kNodes;
    const auto scene = loadText(dir / "sparse.gltf", g.document(body));
    ASSERT_EQ(scene->positions.size(), 4u);
    EXPECT_EQ(scene->positions[0], vec3(0, 0, 0));
    EXPECT_EQ(scene->positions[1], vec3(5, 0, 0));
    EXPECT_EQ(scene->positions[2], acc == withBase ? vec3(0, 1, 0) : vec3(0, 0, 0));
    EXPECT_EQ(scene->positions[3], vec3(5, 5, 0));
  }
}

TEST(GltfSparseAccessor, HostileListsAreRefused) {
  const fs::path dir = scratch();
  struct Case {
    const char* what;
    std::vector<uint16_t> indices;
    int count;
    const char* accessorCount;
    const char* words;
  };
  for (const Case& c : {Case{"index past the end", {1, 9}, 2, "4", "past the accessor"},
                        Case{"not increasing", {2, 1}, 2, "4", "increase strictly"},
                        Case{"more than the accessor", {0, 1}, 5, "4", "sparse count"},
                        Case{"list past its view", {0, 1}, 3, "4", "reads past the end"},
                        Case{"zeros beyond the limit", {0, 1}, 2, "100000000", "sparse without a bufferView"}}) {
    MiniGltf g;
    const int indexView = g.addView(c.indices.data(), c.indices.size() * 2);
    const float values[] = {1, 1, 1, 2, 2, 2};
    const int valueView = g.addView(values, sizeof values);
    const int acc = g.addAccessor(std::string("{\"componentType\":5126,\"count\":") + c.accessorCount +
                                  ",\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[2,2,2],\"sparse\":{\"count\":" +
                                  std::to_string(c.count) + ",\"indices\":{\"bufferView\":" + std::to_string(indexView) +
                                  ",\"componentType\":5123},\"values\":{\"bufferView\":" + std::to_string(valueView) + "}}}");
    const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(acc) + "}}]}]" + kNodes;
    SCOPED_TRACE(c.what);
    expectRefused([&] { loadText(dir / "bad.gltf", g.document(body)); }, c.words);
  }
}

TEST(GltfInstancing, EachInstanceIsDrawnAtItsTransform) {
  Square sq;
  const float t[] = {0, 0, 0, 10, 0, 0, 0, 20, 0};
  const int tv = sq.g.addView(t, sizeof t);
  const int ta = sq.g.addAccessor("{\"bufferView\":" + std::to_string(tv) + ",\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}");
  const float sc[] = {1, 1, 1, 2, 2, 2, 1, 1, 1};
  const int sv = sq.g.addView(sc, sizeof sc);
  const int sa = sq.g.addAccessor("{\"bufferView\":" + std::to_string(sv) + ",\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}");
  const std::string body = sq.mesh() + R"(,"extensionsUsed":["EXT_mesh_gpu_instancing"],"extensionsRequired":["EXT_mesh_gpu_instancing"],
"nodes":[{"mesh":0,"translation":[0,0,-1],"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":)" +
                           std::to_string(ta) + ",\"SCALE\":" + std::to_string(sa) + R"(}}}}],"scenes":[{"nodes":[0]}])";
  const auto scene = loadText(scratch() / "inst.gltf", sq.g.document(body));
  ASSERT_EQ(scene->triangles.size(), 6u) << allWarnings(*scene);
  // Node transform x instance transform: the second square is scaled 2 about its own origin, then moved.
  EXPECT_EQ(scene->boundsMin(), vec3(-1, -2, -1));
  EXPECT_EQ(scene->boundsMax(), vec3(12, 21, -1));
  EXPECT_TRUE(scene->warnings.empty()) << allWarnings(*scene);
}

TEST(GltfInstancing, TheTriangleLimitCountsEveryInstance) {
  // 2^26 instances of two triangles: refused from the declared counts, before anything is read.
  Square sq;
  const int ta = sq.g.addAccessor("{\"bufferView\":0,\"componentType\":5126,\"count\":67108864,\"type\":\"VEC3\"}");
  const std::string body = sq.mesh() + R"(,"nodes":[{"mesh":0,"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":)" +
                           std::to_string(ta) + R"(}}}}],"scenes":[{"nodes":[0]}])";
  expectRefused([&] { loadText(scratch() / "many.gltf", sq.g.document(body)); }, "triangles");
}

TEST(GltfTextures, TransformSetsAlphaAndDataTexturesAreRead) {
  const fs::path dir = scratch();
  const std::vector<unsigned char> png = encodePng(2, 2, std::vector<float>(12, 0.5f), 0.0f);
  std::ofstream(dir / "t.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  Square sq;
  const float uv1[] = {0, 0, 1, 0, 1, 1, 0, 1};
  const int v1 = sq.g.addView(uv1, sizeof uv1);
  const int a1 = sq.g.addAccessor("{\"bufferView\":" + std::to_string(v1) + ",\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"}");
  const std::string body = sq.mesh(",\"TEXCOORD_1\":" + std::to_string(a1), ",\"material\":0") + R"(,
"extensionsUsed":["KHR_texture_transform"],"extensionsRequired":["KHR_texture_transform"],
"materials":[{"name":"m","alphaMode":"MASK","alphaCutoff":0.25,
  "pbrMetallicRoughness":{"baseColorFactor":[1,1,1,0.5],
    "baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"offset":[0.5,0],"rotation":1.5707963,"scale":[2,3]}}},
    "metallicRoughnessTexture":{"index":0,"texCoord":1}},
  "normalTexture":{"index":0,"scale":0.5}}],
"textures":[{"source":0}],"images":[{"uri":"t.png"}])" + kNodes;
  const auto scene = loadText(dir / "tex.gltf", sq.g.document(body));
  const Material& m = scene->materials.at(0);
  EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(m.alpha, 0.5f);
  EXPECT_FLOAT_EQ(m.alphaCutoff, 0.25f);
  EXPECT_FLOAT_EQ(m.normalScale, 0.5f);
  ASSERT_TRUE(m.baseColorTexture.used() && m.metallicRoughnessTexture.used() && m.normalTexture.used());
  // One image, read twice: as sRGB colour with alpha, and as linear data.
  EXPECT_NE(m.baseColorTexture.index, m.metallicRoughnessTexture.index);
  EXPECT_EQ(m.metallicRoughnessTexture.index, m.normalTexture.index);
  EXPECT_EQ(m.metallicRoughnessTexture.texCoord, 1);
  // uv (1, 0): scaled to (2, 0), turned a quarter (Khronos' direction: (u, v) -> (v, -u)), offset by (0.5, 0).
  const vec2 t = m.baseColorTexture.apply(vec2(1, 0));
  EXPECT_NEAR(t.x, 0.5f, 1e-6f);
  EXPECT_NEAR(t.y, -2.0f, 1e-6f);
  const vec2 t2 = m.baseColorTexture.apply(vec2(0, 1));
  EXPECT_NEAR(t2.x, 3.5f, 1e-6f);
  EXPECT_NEAR(t2.y, 0.0f, 1e-6f);
  // TEXCOORD_1 was kept for the texture that names it.
  EXPECT_EQ(scene->uvs1.size(), 4u);
  EXPECT_FALSE(scene->tangents.empty()) << "tangents made for the normal map";
  for (const std::string& w : scene->warnings)
    EXPECT_EQ(w.find("not supported"), std::string::npos) << w;
}

TEST(GltfHostile, ANormalMapWithNothingToMakeTangentsFromIsLeftOutNotACrash) {
  // POSITION only: no TANGENT, no TEXCOORD_0, and no other mesh with tangents.
  const fs::path dir = scratch();
  const std::vector<unsigned char> png = encodePng(1, 1, {0.5f, 0.5f, 1.0f}, 0.0f);
  std::ofstream(dir / "n.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  MiniGltf g;
  const int pos = g.positions({vec3(-1, -1, 0), vec3(1, -1, 0), vec3(0, 1, 0)});
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) +
                           R"(},"material":0}]}],"materials":[{"normalTexture":{"index":0}}],
"textures":[{"source":0}],"images":[{"uri":"n.png"}],
"extensionsUsed":["KHR_lights_punctual"],"extensions":{"KHR_lights_punctual":{"lights":[{"type":"directional","intensity":683}]}},
"cameras":[{"type":"perspective","perspective":{"yfov":0.8,"znear":0.01}}],
"nodes":[{"mesh":0},{"camera":0,"translation":[0,0,3]},{"extensions":{"KHR_lights_punctual":{"light":0}}}],"scenes":[{"nodes":[0,1,2]}])";
  const auto scene = loadText(dir / "n.gltf", g.document(body));
  EXPECT_TRUE(scene->tangents.empty());
  bool warned = false;
  for (const std::string& w : scene->warnings) warned = warned || w.find("the map is not applied") != std::string::npos;
  EXPECT_TRUE(warned) << allWarnings(*scene);
  RenderSettings s;
  s.width = s.height = 8;
  s.spp = 2;
  const Film film = renderImage(*scene, s, 8, 1);
  EXPECT_EQ(film.nonFinite(), 0u);
  double sum = 0.0;
  for (float v : film.mean()) sum += v;
  EXPECT_GT(sum, 0.0) << "lit as if it had no normal map";
}

TEST(GltfHostile, VerticesCountAgainstALimitThroughEveryInstance) {
  // A few indices over a zero-based sparse POSITION accessor of 2^26
  // elements, instanced four times: 2^28 vertices copied, refused before any is read.
  MiniGltf g;
  const int idx = g.indices({0, 1, 2});
  const uint16_t which[] = {1};
  const int iv = g.addView(which, sizeof which);
  const float one[] = {1, 0, 0};
  const int vv = g.addView(one, sizeof one);
  const int pos = g.addAccessor("{\"componentType\":5126,\"count\":67108864,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,0,0],"
                                "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":" + std::to_string(iv) +
                                ",\"componentType\":5123},\"values\":{\"bufferView\":" + std::to_string(vv) + "}}}");
  const float t[] = {0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0};
  const int tv = g.addView(t, sizeof t);
  const int ta = g.addAccessor("{\"bufferView\":" + std::to_string(tv) + ",\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}");
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) +
                           "},\"indices\":" + std::to_string(idx) + "}]}]," +
                           R"("nodes":[{"mesh":0,"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":)" +
                           std::to_string(ta) + R"(}}}}],"scenes":[{"nodes":[0]}])";
  expectRefused([&] { loadText(scratch() / "v.gltf", g.document(body)); }, "vertices");
}

TEST(GltfHostile, VertexColoursOutsideTheUnitRangeAreClamped) {
  Square sq;
  const float rgb[] = {2, -1, NAN, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
  const int view = sq.g.addView(rgb, sizeof rgb);
  const int acc = sq.g.addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}");
  const auto scene = loadText(scratch() / "c.gltf", sq.g.document(sq.mesh(",\"COLOR_0\":" + std::to_string(acc)) + kNodes));
  ASSERT_EQ(scene->colors.size(), 4u);
  EXPECT_EQ(scene->colors[0], vec4(1.0f, 0.0f, 1.0f, 1.0f));
  bool warned = false;
  for (const std::string& w : scene->warnings) warned = warned || w.find("COLOR_0 outside") != std::string::npos;
  EXPECT_TRUE(warned) << allWarnings(*scene);
}

TEST(GltfFeaturesCostNothing, APlainSceneKeepsNoOptionalAttributes) {
  Square sq;
  const auto scene = loadText(scratch() / "plain.gltf", sq.g.document(sq.mesh() + kNodes));
  EXPECT_TRUE(scene->colors.empty());
  EXPECT_TRUE(scene->uvs1.empty());
  EXPECT_TRUE(scene->tangents.empty());
  EXPECT_TRUE(scene->textures.empty());
}

TEST(GltfFramingCamera, AFlatModelIsSeenFromAbove) {
  // A floor in y = 0 seen from the old default (along -Z at its height)
  // vanishes edge-on; the framing camera looks down at it from 25 degrees up.
  MiniGltf g;
  const int pos = g.positions({vec3(-1, 0, 1), vec3(1, 0, 1), vec3(1, 0, -1), vec3(-1, 0, -1)});
  const int idx = g.indices({0, 1, 2, 0, 2, 3});
  const std::string body = "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) +
                           "},\"indices\":" + std::to_string(idx) + "}]}]" + kNodes;
  const auto scene = loadText(scratch() / "floor.gltf", g.document(body));
  const Camera c = scene->cameraFor(64, 64);
  EXPECT_NEAR(c.forward.y, -std::sin(25.0f * kPi / 180.0f), 1e-5f) << "looking down 25 degrees";
  EXPECT_LT(c.forward.x, -0.1f) << "turned: from the +X side";
  EXPECT_LT(c.forward.z, -0.5f);
  // It looks at the centre, and the whole bounding sphere is in view.
  const vec3 toCentre = glm::normalize(-c.position);
  EXPECT_GT(glm::dot(toCentre, c.forward), 1.0f - 1e-6f);
  const float radius = std::sqrt(2.0f);
  EXPECT_LE(std::asin(radius / glm::length(c.position)), 0.5f * c.yfov + 1e-5f);
  // And the floor covers the middle of the image.
  SurfacePoint hit;
  RayCounters counters;
  const Ray r = c.generateRay(32, 32, 64, 64);
  EXPECT_TRUE(scene->intersect(r.origin, r.direction, 1e30f, hit, counters));
}

}  // namespace
}  // namespace tessera
