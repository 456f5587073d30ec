// Scenes from files: glTF (bundled BoxTextured, and a fixture with node transforms and an
// embedded texture) and OBJ + MTL + texture load, keep texture orientation, and synthesise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "synth/synth_support.h"
#include "texel/core/error.h"
#include "texel/core/srgb.h"
#include "texel/gpu/context.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/synth/poses.h"
#include "texel/synth/scene_check.h"
#include "texel/synth/scene_renderer.h"

namespace fs = std::filesystem;
using namespace texel;
using namespace texel::synth;

namespace {

// An 8x8 texture of four 4x4 quadrants: top-left red, top-right green, bottom-left blue,
// bottom-right white. (Quadrants of several texels, so that bilinear magnification leaves the
// middle of each pure: with one texel per quadrant, a probe a fraction of a pixel off the texel
// centre already mixes in a few per cent of the neighbours.)
ImageU8 quadrant_texture() {
  ImageU8 t(8, 8, 3, 0);
  const uint8_t c[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int k = 0; k < 3; ++k) t.at(x, y, k) = c[(y / 4) * 2 + x / 4][k];
  return t;
}

std::string base64(const std::string& in) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t n = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(n >> s) & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t n = uint8_t(in[i]) << 16;
    out += std::string{kAlphabet[(n >> 18) & 63], kAlphabet[(n >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const uint32_t n = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += std::string{kAlphabet[(n >> 18) & 63], kAlphabet[(n >> 12) & 63], kAlphabet[(n >> 6) & 63], '='};
  }
  return out;
}

// A unit quad in z = 0 with the quadrant texture, as a glTF 2.0 file with the buffer and the
// PNG embedded as data URIs; parent node translated by (10, 0, 0), child scaled by 2. `u0` is the
// first vertex's u (a NaN makes a broken file).
fs::path write_gltf_fixture(const fs::path& dir, float u0 = 0) {
  std::string buf;
  auto put = [&](const auto& v) { buf.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const float pos[4][3] = {{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}};
  const float uv[4][2] = {{u0, 1}, {1, 1}, {1, 0}, {0, 0}};  // glTF: (0, 0) is the image's top-left
  const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
  put(pos);
  put(uv);
  put(idx);
  const std::string gltf = R"({
  "asset": {"version": "2.0"},
  "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"translation": [10, 0, 0], "children": [1]}, {"scale": [2, 2, 2], "mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
  "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
  "textures": [{"source": 0}],
  "images": [{"uri": "data:image/png;base64,)" + base64(encode_png(quadrant_texture())) + R"("}],
  "buffers": [{"byteLength": 92, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                  {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-0.5, -0.5, 0], "max": [0.5, 0.5, 0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]
})";
  const fs::path p = dir / "quad.gltf";
  write_file_atomic(p, gltf);
  return p;
}

// Two unit quads side by side in z = 0 (left x in -1..0, right 0..1), one mesh of two primitives
// whose COLOR_0 multiplies the material's factor (0.5, 1, 1): the left's is float RGBA red, the
// right's normalized unsigned-byte RGBA green.
fs::path write_vertex_colour_fixture(const fs::path& dir) {
  std::string buf;
  auto put = [&](const auto& v) { buf.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const float left[4][3] = {{-1, -0.5f, 0}, {0, -0.5f, 0}, {0, 0.5f, 0}, {-1, 0.5f, 0}};
  const float right[4][3] = {{0, -0.5f, 0}, {1, -0.5f, 0}, {1, 0.5f, 0}, {0, 0.5f, 0}};
  const float red[4][4] = {{1, 0, 0, 1}, {1, 0, 0, 1}, {1, 0, 0, 1}, {1, 0, 0, 1}};
  const uint8_t green[4][4] = {{0, 255, 0, 255}, {0, 255, 0, 255}, {0, 255, 0, 255}, {0, 255, 0, 255}};
  const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
  put(left);
  put(right);
  put(red);
  put(green);
  put(idx);
  const std::string gltf = R"({
  "asset": {"version": "2.0"},
  "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 2}, "indices": 4, "material": 0},
                             {"attributes": {"POSITION": 1, "COLOR_0": 3}, "indices": 4, "material": 0}]}],
  "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1, 1, 1]}}],
  "buffers": [{"byteLength": 188, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 64}, {"buffer": 0, "byteOffset": 160, "byteLength": 16},
                  {"buffer": 0, "byteOffset": 176, "byteLength": 12}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -0.5, 0], "max": [0, 0.5, 0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, -0.5, 0], "max": [1, 0.5, 0]},
    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC4"},
    {"bufferView": 3, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"},
    {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}]
})";
  const fs::path p = dir / "colours.gltf";
  write_file_atomic(p, gltf);
  return p;
}

// The linear colour the scene renderer gives the world point `w`, seen head-on from 3 m.
Eigen::Vector3f colour_at(const Scene& scene, const Vec3d& w) {
  auto ctx = gpu::create_headless_context();
  SceneRenderer r(scene);
  SynthOptions o;
  o.color_w = 64, o.color_h = 48;
  const Intrinsics k = o.color_intrinsics();
  const Mat4d pose = look_at(Vec3d(0, 0, 3), Vec3d::Zero());
  const ImageF img = r.color(k, pose, 1);
  const auto px = k.project((pose.inverse() * w.homogeneous()).head<3>());
  EXPECT_TRUE(px);
  if (!px) return Eigen::Vector3f::Constant(-1);
  const int u = static_cast<int>(px->x()), v = static_cast<int>(px->y());
  EXPECT_FLOAT_EQ(img.at(u, v, 3), 1.0f);
  return {img.at(u, v, 0), img.at(u, v, 1), img.at(u, v, 2)};
}

// The same quad (unscaled, at the origin) as OBJ + MTL + PNG texture; OBJ's vt has t up.
fs::path write_obj_fixture(const fs::path& dir) {
  fs::create_directories(dir);
  write_file_atomic(dir / "quad.obj",
                    "mtllib quad.mtl\nv -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl mat\nf 1/1 2/2 3/3 4/4\n");
  write_file_atomic(dir / "quad.mtl", "newmtl mat\nKd 1 1 1\nmap_Kd tex.png\n");
  save_png(dir / "tex.png", quadrant_texture());
  return dir / "quad.obj";
}

// Renders the quad centred at `center` (side `side`) head-on and checks the colour at the
// middle of each quadrant (linear light; the texture's pure colours stay pure).
void expect_quadrants(const Scene& scene, const Vec3d& center, double side) {
  auto ctx = gpu::create_headless_context();
  SceneRenderer r(scene);
  SynthOptions o;
  o.color_w = 64, o.color_h = 48;
  const Intrinsics k = o.color_intrinsics();
  const Mat4d pose = look_at(center + Vec3d(0, 0, 3 * side), center);
  const ImageF img = r.color(k, pose, 1);
  const Mat4d cam_from_world = pose.inverse();
  struct Probe {
    double dx, dy;
    Eigen::Vector3f rgb;
    const char* name;
  } probes[] = {{-0.25, 0.25, {1, 0, 0}, "upper-left red"},
                {0.25, 0.25, {0, 1, 0}, "upper-right green"},
                {-0.25, -0.25, {0, 0, 1}, "lower-left blue"},
                {0.25, -0.25, {1, 1, 1}, "lower-right white"}};
  for (const Probe& p : probes) {
    const Vec3d w = center + side * Vec3d(p.dx, p.dy, 0);
    const auto px = k.project((cam_from_world * w.homogeneous()).head<3>());
    ASSERT_TRUE(px);
    const int u = static_cast<int>(px->x()), v = static_cast<int>(px->y());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.at(u, v, c), p.rgb[c], 0.02) << p.name << " channel " << c;
    EXPECT_FLOAT_EQ(img.at(u, v, 3), 1.0f);
  }
  EXPECT_FLOAT_EQ(img.at(0, 0, 3), 0.0f);  // background: no coverage
}

}  // namespace

TEST(SynthScene, GltfNodeTransformsAndEmbeddedTexture) {
  const auto dir = test::temp_dir();
  const Scene s = load_scene(write_gltf_fixture(dir));
  ASSERT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.triangle_count(), 2u);
  const Aabb b = s.bounds();
  EXPECT_TRUE(b.lo.isApprox(Vec3d(9, -1, 0), 1e-6)) << b.lo.transpose();
  EXPECT_TRUE(b.hi.isApprox(Vec3d(11, 1, 0), 1e-6)) << b.hi.transpose();
  EXPECT_TRUE(s.hint.target.isApprox(Vec3d(10, 0, 0)));
  expect_quadrants(s, Vec3d(10, 0, 0), 2.0);
}

TEST(SynthScene, ObjWithMtlTextureKeepsOrientationAndSynthesises) {
  const auto dir = test::temp_dir();
  const fs::path obj = write_obj_fixture(dir / "obj");
  const Scene s = load_scene(dir / "obj");  // the folder's one scene file
  ASSERT_EQ(s.textures.size(), 1u);
  expect_quadrants(s, Vec3d::Zero(), 1.0);

  SynthOptions o = test::small_options();
  o.scene = obj;
  synthesize(o, dir / "ds");
  const TexelModel m = load_dataset(dir / "ds");
  EXPECT_EQ(m.scans.size(), 2u);
  EXPECT_GT(m.scans[0].valid_count(), 0u);
}

// Sweep 26: vertex colours were dropped, so a scene coloured only by them (a scanned mesh, a
// glTF with COLOR_0) synthesised white scans. glTF's are linear and multiply the factor; OBJ's
// "v x y z r g b" are sRGB. A texture on TEXCOORD_1 reads that set, not TEXCOORD_0.
TEST(SynthScene, VertexColoursAndTheTexturesCoordinateSetShow) {
  const fs::path dir = test::temp_dir();
  const Scene s = load_scene(write_vertex_colour_fixture(dir));
  const Eigen::Vector3f left = colour_at(s, Vec3d(-0.5, 0, 0)), right = colour_at(s, Vec3d(0.5, 0, 0));
  EXPECT_TRUE(left.isApprox(Eigen::Vector3f(0.5f, 0, 0), 1e-3)) << left.transpose();
  EXPECT_TRUE(right.isApprox(Eigen::Vector3f(0, 1, 0), 1e-3)) << right.transpose();
  {  // a VEC3 COLOR_0 (no alpha) under alphaMode MASK: opaque, not discarded (assimp gives alpha 0)
    nlohmann::json j = nlohmann::json::parse(read_file(dir / "colours.gltf"));
    j["accessors"][2]["type"] = "VEC3";
    j["bufferViews"][2]["byteStride"] = 16;
    j["materials"][0]["alphaMode"] = "MASK";
    write_file_atomic(dir / "vec3.gltf", j.dump());
    const Eigen::Vector3f rgb = colour_at(load_scene(dir / "vec3.gltf"), Vec3d(-0.5, 0, 0));
    EXPECT_TRUE(rgb.isApprox(Eigen::Vector3f(0.5f, 0, 0), 1e-3)) << rgb.transpose();
  }
  {  // an integer COLOR_0 without "normalized" would read 0..255
    nlohmann::json j = nlohmann::json::parse(read_file(dir / "colours.gltf"));
    j["accessors"][3].erase("normalized");
    write_file_atomic(dir / "unnormalized.gltf", j.dump());
    const std::string e = test::error_of([&] { load_scene(dir / "unnormalized.gltf"); });
    EXPECT_NE(e.find("mesh 0 primitive 1 COLOR_0 is accessor 3 of integers without"), std::string::npos) << e;
  }
  fs::create_directories(dir / "obj");
  write_file_atomic(dir / "obj" / "grey.obj",
                    "v -0.5 -0.5 0 0.5 0.5 0.5\nv 0.5 -0.5 0 0.5 0.5 0.5\nv 0.5 0.5 0 0.5 0.5 0.5\nv -0.5 0.5 0 0.5 0.5 0.5\n"
                    "f 1 2 3 4\n");
  const Eigen::Vector3f grey = colour_at(load_scene(dir / "obj" / "grey.obj"), Vec3d::Zero());
  EXPECT_NEAR(grey[0], srgb_to_linear(0.5f), 2e-3) << grey.transpose();  // 0.214, not 0.5 nor white
  {  // the quadrant texture through TEXCOORD_1; TEXCOORD_0 then reads the positions' first 32
     // bytes as coordinates, which put other quadrants at the probes
    fs::create_directories(dir / "uv1");
    nlohmann::json j = nlohmann::json::parse(read_file(write_gltf_fixture(dir / "uv1")));
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 32}});
    j["accessors"].push_back({{"bufferView", 3}, {"componentType", 5126}, {"count", 4}, {"type", "VEC2"}});
    j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 3;
    j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = 1;
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1;
    write_file_atomic(dir / "uv1" / "quad.gltf", j.dump());
    expect_quadrants(load_scene(dir / "uv1" / "quad.gltf"), Vec3d(10, 0, 0), 2.0);
  }
}

// The bundled Khronos BoxTextured (a 1 m cube with the Cesium logo, REPEAT-wrapped).
TEST(SynthScene, GltfBoxTexturedRendersTheTexturedCube) {
  const auto dir = test::temp_dir();
  SynthOptions o = test::small_options();
  o.scene = test::data_dir() / "gltf-boxtextured";
  o.color_w = 96, o.color_h = 72;
  o.ladar.sigma0 = o.ladar.sigma1 = 0;
  o.ladar.beam_sigma = 0;
  synthesize(o, dir / "ds");
  const TexelModel m = load_dataset(dir / "ds");
  ASSERT_EQ(m.scans.size(), 2u);
  for (const TexelImage& s : m.scans) {
    ASSERT_GT(s.valid_count(), 50u);
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u)
        if (s.valid(u, v)) {
          EXPECT_LE(s.point_world(u, v).cwiseAbs().maxCoeff(), 0.5 + 1e-3);
        }
  }
  ASSERT_EQ(m.test_views.size(), 1u);
  const ImageU8 rgba = load_color(m.test_views[0].color_path, true);
  double covered = 0, sum = 0, sum2 = 0;
  for (int i = 0; i < rgba.w * rgba.h; ++i) {
    const uint8_t* p = &rgba.data[4 * static_cast<size_t>(i)];
    covered += p[3] / 255.0;
    if (p[3] == 255) {
      sum += p[1];
      sum2 += double(p[1]) * p[1];
    }
  }
  const double frac = covered / (rgba.w * rgba.h);
  EXPECT_GT(frac, 0.1);
  EXPECT_LT(frac, 0.9);
  const double n = frac * rgba.w * rgba.h, mean = sum / n;
  EXPECT_GT(std::sqrt(sum2 / n - mean * mean), 20) << "the texture shows (not one flat colour)";
}

TEST(SynthScene, BadSceneFilesNameTheFile) {
  const auto dir = test::temp_dir();
  write_file_atomic(dir / "broken.gltf", "{ not json");
  try {
    load_scene(dir / "broken.gltf");
    FAIL() << "broken glTF accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.gltf"), std::string::npos) << e.what();
  }
  fs::create_directories(dir / "empty");
  EXPECT_THROW(load_scene(dir / "empty"), Error);
  // A NaN or infinite vertex, a scene that is one point, and one whose triangles are lines.
  const std::pair<const char*, const char*> cases[] = {
      {"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "nan.obj: vertex 1 is not finite"},
      {"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", "inf.obj: vertex 3 is not finite"},
      {"v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n", "point.obj: the scene has zero extent"},
      // assimp reads "abc" as 0 and then reports "vertex index out of range".
      {"v 0 0 0\nv 1 0 0\nv abc 1 0\nf 1 2 3\n", "abc.obj: line 3: 'abc' is not a number (in a 'v' line)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n", "short.obj: line 3: 'v' needs 3 numbers, it has 2"},
      // A NaN texture coordinate or colour would render black, not fail.
      {"mtllib nan.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n", "nancolour.obj: material 1 'm': base colour is not finite"},
      {"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "line.obj: no triangle of the scene has any area"},
      // Damaged glTF containers say what is wrong (assimp would say "No suitable reader found").
      {"[1, 2]", "array.gltf: a glTF file must hold a JSON object"},
      {"{\"asset\": {\"version\": \"1.0\"}}", "old.gltf: texel reads glTF 2.x"},
      {"glTF\x01", "short.glb: not a GLB file, or cut short"},
      {"{\"asset\": {\"version\": \"2.0\"}, \"extensionsRequired\": [\"KHR_materials_unlit\", \"KHR_draco_mesh_compression\"]}",
       "draco.gltf: requires the glTF extension KHR_draco_mesh_compression, which texel does not read"},
  };
  write_file_atomic(dir / "nan.mtl", "newmtl m\nKd nan 0.5 0.5\n");
  for (const auto& [obj, message] : cases) {
    const std::string name = std::string(message).substr(0, std::string(message).find(':'));
    write_file_atomic(dir / name, obj);
    try {
      load_scene(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  try {
    fs::create_directories(dir / "nanuv");
    load_scene(write_gltf_fixture(dir / "nanuv", std::nanf("")));
    ADD_FAILURE() << "a NaN texture coordinate accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("quad.gltf: texture coordinate of vertex 1 is not finite"), std::string::npos) << e.what();
  }
  // A face of many corners (a continued line counts as one) would keep assimp's ear clipping
  // busy for minutes at 300,000; one at the limit loads.
  std::string ring = "v 0 0 0 # a comment\nv 1 0 0#another\r\nvt 0 0 # uv\nv 0 1 0\nf";
  for (int c = 0; c < kMaxObjFaceCorners; ++c) ring += c == 5000 ? " \\\n" + std::to_string(c % 3 + 1) : " " + std::to_string(c % 3 + 1);
  write_file_atomic(dir / "ring.obj", ring + "\n");
  EXPECT_NO_THROW(load_scene(dir / "ring.obj"));
  write_file_atomic(dir / "ring.obj", ring + " 1\n");
  try {
    load_scene(dir / "ring.obj");
    ADD_FAILURE() << "a face of " << kMaxObjFaceCorners + 1 << " corners accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fmt::format("ring.obj: line 5: a face of {} corners", kMaxObjFaceCorners + 1)),
              std::string::npos)
        << e.what();
  }
  write_file_atomic(dir / "version.glb", std::string("glTF\x09\0\0\0\x14\0\0\0\0\0\0\0JSON", 20));
  try {
    load_scene(dir / "version.glb");
    ADD_FAILURE() << "a GLB of version 9 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("version.glb: texel reads GLB version 2; this file says 9"), std::string::npos)
        << e.what();
  }
}

// Spec breaks that assimp reads without a word, drawing a scene that is not the file's (a
// stride of 2 bytes, a VEC2 POSITION, a short matrix, a zero quaternion), and ones that run past
// the data or loop: each is refused with a message naming the file and the part.
TEST(SynthScene, GltfSpecBreaksAreNamed) {
  const fs::path dir = test::temp_dir();
  const nlohmann::json good = nlohmann::json::parse(read_file(write_gltf_fixture(dir)));
  load_scene(dir / "quad.gltf");  // the unbroken fixture loads
  {  // and so do the optional parts left out or empty: no 'scene', no children, normalized UVs
    nlohmann::json j = good;
    j.erase("scene");
    j["nodes"][1]["children"] = nlohmann::json::array();
    j["accessors"][1]["componentType"] = 5123;
    j["accessors"][1]["normalized"] = true;
    j["accessors"][1]["count"] = 2;  // 2 x 4 bytes of the 32
    write_file_atomic(dir / "optional.gltf", j.dump());
    EXPECT_NO_THROW(load_scene(dir / "optional.gltf"));
  }
  using Break = void (*)(nlohmann::json&);
  const std::pair<Break, const char*> cases[] = {
      {[](nlohmann::json& j) { j["bufferViews"][0]["byteStride"] = 2; },
       "bufferView 0 has a byteStride of 2; glTF allows a multiple of 4 from 4 to 252"},
      {[](nlohmann::json& j) { j["accessors"][0]["type"] = "VEC2"; },
       "mesh 0 primitive 0 POSITION is accessor 0 of type \"VEC2\" and componentType 5126; glTF requires VEC3"},
      {[](nlohmann::json& j) { j["accessors"][2]["componentType"] = 5122; },
       "mesh 0 primitive 0 indices is accessor 2 of type \"SCALAR\" and componentType 5122; glTF requires SCALAR of 5121, 5123 or 5125"},
      {[](nlohmann::json& j) { j["nodes"][1]["matrix"] = std::vector<double>(15, 1.0); },
       "node 1 'matrix' must be an array of 16 numbers"},
      {[](nlohmann::json& j) {
         j["nodes"][1]["matrix"] = std::vector<double>(16, 0.0);
         j["nodes"][1]["matrix"][0] = "nan";
       },
       "node 1 'matrix' must be an array of 16 finite numbers"},
      {[](nlohmann::json& j) { j["nodes"][0]["rotation"] = {0, 0, 0, 0}; },
       "node 0 'rotation' [0,0,0,0] is not a unit quaternion (length 0)"},
      {[](nlohmann::json& j) {
         j["nodes"].push_back({{"children", {3}}});
         j["nodes"].push_back({{"children", {2}}});
       },
       "node 2 is its own ancestor"},
      {[](nlohmann::json& j) { j["nodes"].push_back({{"children", {1}}}); },
       "node 1 is a child of both node 0 and node 2"},
      {[](nlohmann::json& j) { j["accessors"][0]["count"] = 5; },
       "accessor 0 (5 elements of 12 bytes, stride 12) needs 60 bytes of bufferView 0, which has 48"},
      {[](nlohmann::json& j) { j["bufferViews"][2]["byteLength"] = 100; },
       "bufferView 2 (bytes 80 to 180) runs past the end of buffer 0 (92 bytes)"},
      {[](nlohmann::json& j) { j["meshes"][0]["primitives"][0]["indices"] = 7; },
       "mesh 0 primitive 0 indices is 7, but the file has 3 accessors"},
      {[](nlohmann::json& j) { j["accessors"][1]["byteOffset"] = 2; },
       "accessor 1 starts at byte 2, not a multiple of its component size 4"},
      {[](nlohmann::json& j) { j["nodes"][0]["children"] = {1, 1}; }, "node 0 lists child 1 twice"},
      {[](nlohmann::json& j) { j["scenes"][0]["nodes"] = {0, 1}; },
       "scene 0 lists node 1 as a root, but it is a child of node 0"},
      {[](nlohmann::json& j) {  // assimp's recursive walk overflowed its stack at 30,000 levels
         j["nodes"][1].erase("mesh");
         for (size_t k = 1; k <= kMaxNodeDepth; ++k) j["nodes"][k]["children"] = {k + 1};
         j["nodes"][kMaxNodeDepth + 1] = {{"mesh", 0}};
       },
       "node 1000 lies 1001 levels deep; texel reads node hierarchies of up to 1000 levels"},
      {[](nlohmann::json& j) {
         j["accessors"][1]["componentType"] = 5121;
         j["accessors"][1]["count"] = 2;
       },
       "mesh 0 primitive 0 TEXCOORD_0 is accessor 1 of integers without \"normalized\": true"},
      {[](nlohmann::json& j) { j["bufferViews"][2]["byteStride"] = 4; },
       "mesh 0 primitive 0 indices: bufferView 2 has a byteStride; glTF forbids one on index data"},
  };
  int k = 0;
  for (const auto& [brk, message] : cases) {
    nlohmann::json j = good;
    brk(j);
    const fs::path p = dir / fmt::format("broken{}.gltf", k++);
    write_file_atomic(p, j.dump());
    try {
      load_scene(p);
      ADD_FAILURE() << message << ": accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(p.filename().string() + ": " + message), std::string::npos) << e.what();
    }
  }
}

// A scene's files (glTF buffers and images, OBJ's mtllib and maps) are read only from its folder
// or below: a scene naming "../secret" or "/etc/..." is refused, naming the reference; a link the
// user put inside the folder is still followed.
TEST(SynthScene, ReferencesOutsideTheSceneFolderAreRefused) {
  const auto dir = test::temp_dir();
  const fs::path box = test::data_dir() / "gltf-boxtextured";
  fs::create_directories(dir / "gltf");
  fs::copy_file(box / "BoxTextured0.bin", dir / "BoxTextured0.bin");
  fs::copy_file(box / "CesiumLogoFlat.png", dir / "CesiumLogoFlat.png");
  const std::string gltf = read_file(box / "BoxTextured.gltf");
  auto with = [&](std::string text, const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  const std::string buffer_out = with(gltf, "\"BoxTextured0.bin\"", "\"../BoxTextured0.bin\"");
  // (its buffer in a subfolder, which is inside)
  const std::string image_out = with(with(gltf, "\"CesiumLogoFlat.png\"", "\"../CesiumLogoFlat.png\""),
                                     "\"BoxTextured0.bin\"", "\"sub/BoxTextured0.bin\"");
  fs::create_directories(dir / "gltf" / "sub");
  fs::copy_file(box / "BoxTextured0.bin", dir / "gltf" / "sub" / "BoxTextured0.bin");
  fs::create_directories(dir / "obj");
  write_file_atomic(dir / "m.mtl", "newmtl mat\nKd 1 1 1\n");
  const std::string quad = "v -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                           "usemtl mat\nf 1/1 2/2 3/3 4/4\n";
  write_file_atomic(dir / "obj" / "abs.mtl", "newmtl mat\nKd 1 1 1\nmap_Kd " + (dir / "CesiumLogoFlat.png").string() + "\n");
  const std::pair<fs::path, std::pair<std::string, std::string>> cases[] = {
      {dir / "gltf" / "buffer.gltf", {buffer_out, "'../BoxTextured0.bin', outside the scene's folder"}},
      {dir / "gltf" / "image.gltf", {image_out, "'../CesiumLogoFlat.png', outside the scene's folder"}},
      {dir / "obj" / "mtllib.obj", {"mtllib ../m.mtl\n" + quad, "'../m.mtl', outside the scene's folder"}},
      {dir / "obj" / "abs.obj", {"mtllib abs.mtl\n" + quad, "'../CesiumLogoFlat.png', outside the scene's folder"}},
  };
  for (const auto& [file, text_message] : cases) {
    write_file_atomic(file, text_message.first);
    try {
      load_scene(file);
      ADD_FAILURE() << file << " accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.filename().string() + ": refers to " + text_message.second), std::string::npos) << what;
    }
    fs::remove(file);
  }
  // A reference outside whose file also lies beside the scene (assimp's fallback finds it there)
  // loads: only what is read counts.
  write_file_atomic(dir / "obj" / "m.mtl", "newmtl mat\nKd 1 1 1\n");
  write_file_atomic(dir / "obj" / "beside.obj", "mtllib ../m.mtl\n" + quad);
  EXPECT_NO_THROW(load_scene(dir / "obj" / "beside.obj"));
  // The same references made good by links inside the folder: loaded, texture and all.
  fs::create_symlink(dir / "BoxTextured0.bin", dir / "gltf" / "BoxTextured0.bin");
  fs::create_symlink(dir / "CesiumLogoFlat.png", dir / "gltf" / "CesiumLogoFlat.png");
  write_file_atomic(dir / "gltf" / "linked.gltf", gltf);
  const Scene s = load_scene(dir / "gltf" / "linked.gltf");
  EXPECT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.triangle_count(), 12u);
}

TEST(SynthCli, UnusableSceneOrTestSizeWritesNothing) {
  const auto dir = test::temp_dir();
  write_file_atomic(dir / "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string out = " --out " + test::shell_quote((dir / "x").string()) + " --scans 1 --color-size 16x12 --depth-size 8x6";
  const std::pair<std::string, const char*> cases[] = {
      {"synth --scene " + test::shell_quote((dir / "nan.obj").string()) + out, "nan.obj: vertex 1 is not finite"},
      {"synth --test-size 0x0" + out, "--test-size must be between 1x1"},
      {"synth --test-size 0x10" + out, "--test-size must be between 1x1"},
      // Supersampled beyond the GL's limit: refused before the first scan is drawn, not at the first test view.
      // Poses beyond the world extent are the options' fault, not a file's that was never written.
      {"synth --radius 1e9" + out, "texel synth: error: scan 0 would sit 7.07e+08 m from the origin, beyond the 1e+08 m"},
      {"synth --test-size 16384x16384 --supersample 3" + out,
       "texel synth: error: --test-size 16384x16384 at --supersample 3 needs a render 49152 pixels on a side"},
  };
  for (const auto& [cmd, message] : cases) {
    const auto r = test::run_cli(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << cmd << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << cmd;
  }
}

// assimp's errors in an import that still succeeds are warnings naming the scene: an OBJ whose
// mtllib is missing loads with the default material, and says so.
TEST(SynthCli, MissingMaterialFileIsWarnedAbout) {
  const auto dir = test::temp_dir();
  write_file_atomic(dir / "q.obj", "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto r = test::run_cli("synth --scene " + test::shell_quote((dir / "q.obj").string()) + " --out " +
                               test::shell_quote((dir / "x").string()) + " --scans 1 --color-size 16x12 --depth-size 8x6");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + (dir / "q.obj").string() + ": OBJ: Unable to locate material file nothere.mtl"),
            std::string::npos)
      << r.err;
}

// A texture transform that is used but not required falls back on the untransformed texture:
// the scans would show it misplaced, so synth says so.
TEST(SynthCli, AnUnappliedTextureTransformIsWarnedAbout) {
  const auto dir = test::temp_dir();
  nlohmann::json j = nlohmann::json::parse(read_file(write_gltf_fixture(dir)));
  j["extensionsUsed"] = nlohmann::json::array({"KHR_texture_transform"});
  write_file_atomic(dir / "quad.gltf", j.dump());
  const auto r = test::run_cli("synth --scene " + test::shell_quote((dir / "quad.gltf").string()) + " --out " +
                               test::shell_quote((dir / "x").string()) + " --scans 1 --color-size 16x12 --depth-size 8x6");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("quad.gltf: uses KHR_texture_transform, which texel does not apply"), std::string::npos) << r.err;
}
