// Scenes from files (glTF, GLB, OBJ, ...) through assimp: triangles in world coordinates with
// node transforms applied, base-colour factor and texture (embedded or beside the file).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <set>

#include <assimp/DefaultIOSystem.h>
#include <assimp/DefaultLogger.hpp>
#include <assimp/LogStream.hpp>
#include <assimp/GltfMaterial.h>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/core/lower_case.h"
#include "texel/core/srgb.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/synth/scene_check.h"
#include "texel/synth/scene.h"

namespace fs = std::filesystem;

namespace texel::synth {

namespace {

constexpr double kDefaultFovRad = 60 * 3.14159265358979323846 / 180;

// Scene files a folder may hold, in order of preference.
int scene_file_rank(const fs::path& p) {
  const std::string ext = lower_extension(p);
  if (ext == ".gltf") return 0;
  if (ext == ".glb") return 1;
  if (ext == ".obj") return 2;
  return -1;
}

fs::path find_scene_file(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) fail(dir, "cannot list the folder: " + ec.message());
  // error_code forms throughout: a dangling link or a link loop there is skipped, not thrown.
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) fail(dir, "cannot list the folder: " + ec.message());
    std::error_code type_ec;
    if (it->is_regular_file(type_ec) && !type_ec && scene_file_rank(it->path()) >= 0) found.push_back(it->path());
  }
  if (found.empty()) fail(dir, "no .gltf, .glb or .obj scene file in this folder");
  std::sort(found.begin(), found.end(), [](const fs::path& a, const fs::path& b) {
    return std::make_pair(scene_file_rank(a), a.filename()) < std::make_pair(scene_file_rank(b), b.filename());
  });
  if (found.size() > 1 && scene_file_rank(found[0]) == scene_file_rank(found[1]))
    failf(dir, "several scene files ({}, {}, ...): name one", found[0].filename().string(), found[1].filename().string());
  return found[0];
}

// The files a scene refers to (glTF buffers and images, OBJ's mtllib and texture maps) must lie
// in the scene file's folder or below it: a downloaded scene naming "../../etc/passwd" would
// otherwise read any file the user can. Judged on the path as written (lexically), so that a link
// the user placed inside the folder is still followed.
class SceneFolder {
 public:
  explicit SceneFolder(const fs::path& file) : root_(fs::absolute(file).parent_path().lexically_normal()) {}

  // The reference as seen from the scene's folder ("../x.bin"), or empty when it lies inside.
  std::string outside(const fs::path& p) const {
    const fs::path rel = fs::absolute(p).lexically_normal().lexically_relative(root_);
    if (!rel.empty() && *rel.begin() != "..") return {};
    return rel.empty() ? p.string() : rel.string();
  }

 private:
  fs::path root_;
};

// assimp's file access, confined to the scene's folder; remembers the first reference refused,
// so that the error names it rather than assimp's "cannot open file".
class FolderIO : public Assimp::DefaultIOSystem {
 public:
  explicit FolderIO(const fs::path& file) : folder_(file) {}
  bool Exists(const char* f) const override { return allowed(f) && DefaultIOSystem::Exists(f); }
  Assimp::IOStream* Open(const char* f, const char* mode) override {
    return allowed(f) ? DefaultIOSystem::Open(f, mode) : nullptr;
  }
  // The first reference refused for which no file of the same name was found inside instead:
  // assimp tries several spellings of a reference ("../m/x.mtl", then "x.mtl" beside the scene),
  // and one that resolves inside the folder is fine.
  std::string refused() const {
    for (const auto& [name, ref] : refused_)
      if (!found_inside_.count(name)) return ref;
    return {};
  }

 private:
  bool allowed(const char* f) const {
    const std::string out = folder_.outside(f);
    const std::string name = fs::path(f).filename().string();
    if (!out.empty()) refused_.emplace_back(name, out);
    else if (DefaultIOSystem::Exists(f)) found_inside_.insert(name);
    return out.empty();
  }
  SceneFolder folder_;
  mutable std::vector<std::pair<std::string, std::string>> refused_;  // (file name, reference)
  mutable std::set<std::string> found_inside_;
};

// assimp's errors during an import that still succeeds (an OBJ's mtllib that is missing, a
// material file it cannot parse) are warnings naming the scene: the import would otherwise go on
// silently with default materials.
// Kept, and shown only once the import has succeeded with nothing refused: a failed import's
// own error is the one line then, and a refused reference is not "unable to locate".
class CollectErrors : public Assimp::LogStream {
 public:
  explicit CollectErrors(std::vector<std::string>& out) : out_(out) {}
  void write(const char* message) override {
    std::string m(message);
    // "Error, T0: OBJ: Unable to locate material file x.mtl\n" -> "OBJ: Unable to locate ..."
    if (const size_t colon = m.find(": "); m.rfind("Error", 0) == 0 && colon != std::string::npos) m.erase(0, colon + 2);
    while (!m.empty() && (m.back() == '\n' || m.back() == '\r')) m.pop_back();
    out_.push_back(std::move(m));
  }

 private:
  std::vector<std::string>& out_;
};

// The logger is process-wide in assimp: one import at a time attaches it.
class ImportLog {
 public:
  ImportLog() {
    Assimp::DefaultLogger::create("", Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new CollectErrors(errors), Assimp::Logger::Err);
  }
  ~ImportLog() { Assimp::DefaultLogger::kill(); }
  ImportLog(const ImportLog&) = delete;
  ImportLog& operator=(const ImportLog&) = delete;
  std::vector<std::string> errors;
};

void fail_outside(const fs::path& file, const std::string& ref) {
  failf(file, "refers to '{}', outside the scene's folder: texel reads a scene's files only from its folder or below",
        ref);
}

Mat4d to_eigen(const aiMatrix4x4& m) {
  Mat4d r;
  r << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return r;
}

// Decodes an embedded texture: compressed (PNG/JPEG bytes, mHeight == 0) or raw BGRA texels.
// `ref` is the material's reference ("*0"), named when the texture has no file name of its own.
ImageU8 decode_embedded(const aiTexture& t, const std::string& ref, const fs::path& file) {
  ImageU8 img;
  if (t.mHeight == 0) {
    const cv::Mat bytes(1, static_cast<int>(t.mWidth), CV_8UC1, const_cast<aiTexel*>(t.pcData));
    cv::Mat m = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    if (m.empty()) {
      const std::string name = t.mFilename.length ? t.mFilename.C_Str() : "";
      failf(file, "cannot decode embedded texture {}{} ({} bytes, not a PNG or JPEG image)", ref,
            name.empty() || name == ref ? "" : " '" + name + "'", t.mWidth);
    }
    if (m.depth() != CV_8U) m.convertTo(m, CV_8U, m.depth() == CV_16U ? 1.0 / 257 : 1.0);
    cv::Mat rgba;
    if (m.channels() == 1) cv::cvtColor(m, rgba, cv::COLOR_GRAY2RGBA);
    else if (m.channels() == 3) cv::cvtColor(m, rgba, cv::COLOR_BGR2RGBA);
    else cv::cvtColor(m, rgba, cv::COLOR_BGRA2RGBA);
    img = ImageU8(rgba.cols, rgba.rows, 4);
    for (int y = 0; y < rgba.rows; ++y) std::copy_n(rgba.ptr<uint8_t>(y), rgba.cols * 4, img.row(y));
  } else {
    img = ImageU8(static_cast<int>(t.mWidth), static_cast<int>(t.mHeight), 4);
    for (size_t i = 0; i < static_cast<size_t>(t.mWidth) * t.mHeight; ++i) {
      const aiTexel& p = t.pcData[i];
      img.data[4 * i] = p.r;
      img.data[4 * i + 1] = p.g;
      img.data[4 * i + 2] = p.b;
      img.data[4 * i + 3] = p.a;
    }
  }
  return img;
}

class SceneBuilder {
 public:
  SceneBuilder(const aiScene& ai, fs::path file) : ai_(ai), file_(std::move(file)) {
    const std::string ext = lower_case(file_.extension().string());
    linear_colors_ = ext == ".gltf" || ext == ".glb";
  }

  Scene build() {
    for (unsigned i = 0; i < ai_.mNumMaterials; ++i) scene_.materials.push_back(material(*ai_.mMaterials[i], i));
    if (scene_.materials.empty()) scene_.materials.emplace_back();
    add_node(*ai_.mRootNode, Mat4d::Identity());
    if (scene_.triangle_count() == 0) fail(file_, "the scene has no triangles");
    check_extent();
    scene_.name = file_.filename().string();
    scene_.hint = object_view_hint(scene_.bounds(), kDefaultFovRad);
    return std::move(scene_);
  }

 private:
  // A scene that is a point, or whose triangles are all lines, returns nothing to any scan.
  void check_extent() const {
    const Aabb b = scene_.bounds();
    const double extent = b.size().maxCoeff();
    if (!(extent > 0)) fail(file_, "the scene has zero extent (every vertex at one point)");
    const double min_area = 1e-12 * extent * extent;
    for (const Mesh& m : scene_.meshes)
      for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const auto at = [&](size_t k) {
          const size_t v = 3 * static_cast<size_t>(m.indices[t + k]);
          return Vec3d(m.positions[v], m.positions[v + 1], m.positions[v + 2]);
        };
        if (0.5 * (at(1) - at(0)).cross(at(2) - at(0)).norm() > min_area) return;
      }
    fail(file_, "no triangle of the scene has any area (all are degenerate: points or lines)");
  }

  Material material(const aiMaterial& am, unsigned index) {
    Material m;
    aiColor4D c;
    // A NaN colour would render black in every scan and truth image: refused, naming the material
    // (by index where it has no name).
    const auto name = [&] {
      const std::string n = am.GetName().C_Str();
      return n.empty() ? fmt::format("material {}", index) : fmt::format("material {} '{}'", index, n);
    };
    if (aiGetMaterialColor(&am, AI_MATKEY_BASE_COLOR, &c) == AI_SUCCESS ||
        aiGetMaterialColor(&am, AI_MATKEY_COLOR_DIFFUSE, &c) == AI_SUCCESS) {
      m.base_color = Eigen::Vector4f(c.r, c.g, c.b, c.a);
      // assimp's stand-in for a file without materials (an OBJ without MTL) is 0.6 grey: white
      // here, so that the file's own vertex colours show as they are.
      if (am.GetName() == aiString(AI_DEFAULT_MATERIAL_NAME) && c.r == 0.6f && c.g == 0.6f && c.b == 0.6f &&
          am.GetTextureCount(aiTextureType_DIFFUSE) == 0 && am.GetTextureCount(aiTextureType_BASE_COLOR) == 0)
        m.base_color = Eigen::Vector4f::Ones();
      if (!m.base_color.allFinite())
        failf(file_, "{}: base colour is not finite ({} {} {} {})", name(), c.r, c.g, c.b, c.a);
    }
    aiString mode;
    if (aiGetMaterialString(&am, AI_MATKEY_GLTF_ALPHAMODE, &mode) == AI_SUCCESS && std::string(mode.C_Str()) == "MASK") {
      float cutoff = 0.5f;
      aiGetMaterialFloat(&am, AI_MATKEY_GLTF_ALPHACUTOFF, &cutoff);
      if (!std::isfinite(cutoff)) failf(file_, "{}: alpha cutoff is not finite ({})", name(), cutoff);
      m.alpha_cutoff = cutoff;
    }
    for (const aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
      aiString path;
      aiTextureMapMode map_mode[2] = {aiTextureMapMode_Wrap, aiTextureMapMode_Wrap};
      unsigned uv_set = 0;
      if (aiGetMaterialTexture(&am, type, 0, &path, nullptr, &uv_set, nullptr, nullptr, map_mode) != AI_SUCCESS) continue;
      m.texture = texture(path.C_Str(), map_mode[0] != aiTextureMapMode_Clamp);
      if (uv_set >= AI_MAX_NUMBER_OF_TEXTURECOORDS) failf(file_, "{}: texture coordinate set {} does not exist", name(), uv_set);
      m.uv_set = static_cast<int>(uv_set);
      break;
    }
    return m;
  }

  int texture(const std::string& ref, bool repeat) {
    const std::string key = ref + (repeat ? "#r" : "#c");
    if (auto it = textures_.find(key); it != textures_.end()) return it->second;
    Texture t;
    t.repeat = repeat;
    if (const aiTexture* emb = ai_.GetEmbeddedTexture(ref.c_str())) {
      t.rgba = decode_embedded(*emb, ref, file_);
    } else {
      std::string rel = ref;
      std::replace(rel.begin(), rel.end(), '\\', '/');
      const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : file_.parent_path() / rel;
      if (const std::string out = SceneFolder(file_).outside(p); !out.empty()) fail_outside(file_, out);
      t.rgba = load_color(p, true);
    }
    scene_.textures.push_back(std::move(t));
    const int index = static_cast<int>(scene_.textures.size()) - 1;
    textures_[key] = index;
    return index;
  }

  void add_node(const aiNode& node, const Mat4d& parent) {
    const Mat4d world = parent * to_eigen(node.mTransformation);
    for (unsigned k = 0; k < node.mNumMeshes; ++k) add_mesh(*ai_.mMeshes[node.mMeshes[k]], world);
    for (unsigned k = 0; k < node.mNumChildren; ++k) add_node(*node.mChildren[k], world);
  }

  void add_mesh(const aiMesh& am, const Mat4d& world) {
    if (!(am.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) return;
    Mesh m;
    m.material = am.mMaterialIndex < scene_.materials.size() ? static_cast<int>(am.mMaterialIndex) : 0;
    m.positions.reserve(3 * am.mNumVertices);
    for (unsigned i = 0; i < am.mNumVertices; ++i) {
      const aiVector3D& v = am.mVertices[i];
      const Vec3d p = (world * Vec4d(v.x, v.y, v.z, 1)).head<3>();
      const Eigen::Vector3f pf = p.cast<float>();
      // A NaN or infinite vertex (in the file, or made by a node transform) would put NaN into
      // every scan that sees it: refused before anything is written. Numbered from 1 over the
      // meshes in file order, as OBJ counts its vertices.
      if (!pf.allFinite())
        failf(file_, "vertex {} is not finite ({} {} {}{})", vertices_seen_ + i + 1, v.x, v.y, v.z,
              std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) ? " after its node transform" : "");
      for (int c = 0; c < 3; ++c) m.positions.push_back(pf[c]);
    }
    vertices_seen_ += am.mNumVertices;
    // The coordinate set the material's texture names (glTF texCoord); set 0 where the mesh lacks it.
    const unsigned uv_set = static_cast<unsigned>(scene_.materials[static_cast<size_t>(m.material)].uv_set);
    const unsigned set = am.HasTextureCoords(uv_set) ? uv_set : 0;
    if (set != uv_set && scene_.materials[static_cast<size_t>(m.material)].texture >= 0 && !warned_uv_set_) {
      warned_uv_set_ = true;
      spdlog::warn("{}: a texture reads coordinate set {}, which a mesh lacks: set 0 is used there", file_.string(), uv_set);
    }
    if (am.HasTextureCoords(set)) {
      m.uvs.reserve(2 * am.mNumVertices);
      for (unsigned i = 0; i < am.mNumVertices; ++i) {
        const aiVector3D& t = am.mTextureCoords[set][i];
        // A NaN texture coordinate samples NaN (black) over its triangles.
        if (!std::isfinite(t.x) || !std::isfinite(t.y))
          failf(file_, "texture coordinate of vertex {} is not finite ({} {})", vertices_seen_ - am.mNumVertices + i + 1, t.x,
                t.y);
        m.uvs.push_back(t.x);
        m.uvs.push_back(t.y);
      }
    }
    // Vertex colours multiply the material's colour (glTF: base colour = factor x texture x
    // COLOR_0). glTF's are linear; PLY's and OBJ's are the file's 0..1 sRGB values.
    if (am.HasVertexColors(0)) {
      m.colors.reserve(4 * am.mNumVertices);
      // assimp leaves alpha 0 where the file has no alpha (a glTF VEC3 COLOR_0): a mesh whose every
      // vertex has alpha 0 is taken as opaque, or a MASK material would discard all of it.
      bool any_alpha = false, above_one = false;
      for (unsigned i = 0; i < am.mNumVertices; ++i) any_alpha = any_alpha || am.mColors[0][i].a != 0;
      for (unsigned i = 0; i < am.mNumVertices; ++i) {
        const aiColor4D& c = am.mColors[0][i];
        if (!std::isfinite(c.r) || !std::isfinite(c.g) || !std::isfinite(c.b) || !std::isfinite(c.a))
          failf(file_, "colour of vertex {} is not finite ({} {} {} {})", vertices_seen_ - am.mNumVertices + i + 1, c.r,
                c.g, c.b, c.a);
        above_one = above_one || c.r > 1 || c.g > 1 || c.b > 1;
        for (const float v : {c.r, c.g, c.b})
          m.colors.push_back(linear_colors_ ? std::clamp(v, 0.0f, 1.0f) : srgb_to_linear(std::clamp(v, 0.0f, 1.0f)));
        m.colors.push_back(any_alpha ? std::clamp(c.a, 0.0f, 1.0f) : 1.0f);
      }
      if (above_one && !warned_above_one_) {
        warned_above_one_ = true;
        spdlog::warn("{}: vertex colours above 1 are taken as 1 (colours are 0..1; 0..255 values?)", file_.string());
      }
    }
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      const aiFace& face = am.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      m.indices.insert(m.indices.end(), face.mIndices, face.mIndices + 3);
    }
    if (!m.positions.empty() && !m.indices.empty()) scene_.meshes.push_back(std::move(m));
  }

  const aiScene& ai_;
  fs::path file_;
  Scene scene_;
  std::map<std::string, int> textures_;
  size_t vertices_seen_ = 0;
  bool linear_colors_ = false;  // vertex colours are linear (glTF) rather than sRGB
  bool warned_above_one_ = false, warned_uv_set_ = false;  // once per file
};

}  // namespace

Scene load_scene(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "scene not found");
  const fs::path file = fs::is_directory(path, ec) ? find_scene_file(path) : path;
  check_scene_file(file);
  static std::mutex import_mutex;
  const std::lock_guard<std::mutex> lock(import_mutex);
  ImportLog log;
  Assimp::Importer importer;
  auto* io = new FolderIO(file);
  importer.SetIOHandler(io);  // the importer owns it
  // FlipUVs: assimp hands out texture coordinates with t up; textures are uploaded top row
  // first, so t must point down (the glTF convention).
  const aiScene* ai = importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_SortByPType |
                                                            aiProcess_JoinIdenticalVertices | aiProcess_FlipUVs);
  if (const std::string refused = io->refused(); !refused.empty()) fail_outside(file, refused);
  if (!ai || !ai->mRootNode || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    // assimp gives no reason for some files (a glTF mesh with no primitives): its log may have one.
    std::string why = importer.GetErrorString();
    if (why.empty() && !log.errors.empty()) why = log.errors.front();
    if (why.empty()) why = ai && (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) ? "the scene is incomplete (no mesh to draw?)" : "no reason given";
    fail(file, "cannot import scene: " + why);
  }
  for (const std::string& e : log.errors) spdlog::warn("{}: {}", file.string(), e);
  Scene s = SceneBuilder(*ai, file).build();
  spdlog::info("scene {}: {} meshes, {} triangles, {} textures", file.string(), s.meshes.size(), s.triangle_count(),
               s.textures.size());
  return s;
}

}  // namespace texel::synth
