// What glTF 2.0 (the Khronos specification, §3.6-3.7 and §5) requires of the parts texel draws.
#include "texel/synth/scene_check.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/io/json_parse.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace texel::synth {

namespace {

// A glTF that requires an extension its reader does not apply must not load as something else
// (Draco or meshopt geometry as no triangles, a texture transform as a misplaced texture).
// texel takes geometry and base colour only, so material extensions (shading) and lights, which
// it ignores anyway, are no obstacle.
void check_required_extensions(const json& j, const fs::path& file) {
  const json& req = j.contains("extensionsRequired") ? j["extensionsRequired"] : json::array();
  if (!req.is_array()) fail(file, "'extensionsRequired' must be an array of names");
  for (const json& e : req) {
    if (!e.is_string()) fail(file, "'extensionsRequired' must be an array of names");
    const std::string name = e.get<std::string>();
    // Material extensions change shading, which texel ignores, except spec-gloss: it defines the
    // diffuse colour itself (assimp leaves the base colour white).
    if ((name.rfind("KHR_materials_", 0) == 0 && name != "KHR_materials_pbrSpecularGlossiness") ||
        name == "KHR_lights_punctual")
      continue;
    failf(file, "requires the glTF extension {}, which texel does not read (it reads core glTF 2.0 geometry and base colour)",
          name);
  }
  // Used but not required (a required one failed above): the file falls back on core glTF, which
  // for a texture transform is the untransformed texture. Said, since the scans would show the
  // texture misplaced.
  if (j.contains("extensionsUsed") && j["extensionsUsed"].is_array())
    for (const json& e : j["extensionsUsed"])
      if (e == "KHR_texture_transform")
        spdlog::warn("{}: uses KHR_texture_transform, which texel does not apply: its textures show untransformed",
                     file.string());
}


// Bytes of one component of an accessor's componentType; 0 for a type glTF does not define.
int component_bytes(int64_t type) {
  switch (type) {
    case 5120: case 5121: return 1;  // BYTE, UNSIGNED_BYTE
    case 5122: case 5123: return 2;  // SHORT, UNSIGNED_SHORT
    case 5125: case 5126: return 4;  // UNSIGNED_INT, FLOAT
    default: return 0;
  }
}

// Components of an accessor's type. (Matrices of 1- and 2-byte components pad their columns to 4
// bytes; not applied here, which can only let a too-short view through to assimp's own check.)
int type_components(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

class GltfChecker {
 public:
  GltfChecker(const json& j, const fs::path& file) : j_(j), file_(file) {}

  void run() {
    for (const char* key : {"buffers", "bufferViews", "accessors", "meshes", "nodes", "scenes"})
      if (j_.contains(key) && !j_[key].is_array()) failf(file_, "'{}' must be an array", key);
    for (size_t i = 0; i < count("bufferViews"); ++i) check_buffer_view(i);
    check_index_views();  // before the accessors' bounds, which would blame the stride's length
    for (size_t i = 0; i < count("accessors"); ++i) check_accessor(i);
    for (size_t m = 0; m < count("meshes"); ++m) check_mesh(m);
    for (size_t n = 0; n < count("nodes"); ++n) check_node(n);
    for (size_t s = 0; s < count("scenes"); ++s)
      if (const json& sc = j_["scenes"][s]; sc.is_object() && sc.contains("nodes"))
        index_list(sc["nodes"], "nodes", fmt::format("scene {} 'nodes'", s));
    if (j_.contains("scene")) index(j_["scene"], "scenes", "'scene'");
    check_tree();
  }

 private:
  size_t count(const char* key) const { return j_.contains(key) ? j_[key].size() : 0; }

  const json& object(const char* key, size_t i) const {
    const json& o = j_[key][i];
    if (!o.is_object()) failf(file_, "{} {} must be an object", key, i);
    return o;
  }

  // A non-negative integer (glTF writes indices, counts and byte sizes as JSON integers).
  int64_t integer(const json& v, const std::string& what, int64_t min = 0) const {
    if (!v.is_number_integer() && !(v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))
      failf(file_, "{} must be an integer, not {}", what, v.dump());
    const double d = v.get<double>();
    if (d < static_cast<double>(min) || d > 9e15) failf(file_, "{} is {}, out of range", what, v.dump());
    return static_cast<int64_t>(d);
  }

  int64_t optional_integer(const json& o, const char* key, const std::string& what, int64_t fallback) const {
    return o.contains(key) ? integer(o[key], what + " '" + key + "'") : fallback;
  }

  // An index into the array `key`.
  size_t index(const json& v, const char* key, const std::string& what) const {
    const int64_t i = integer(v, what);
    if (static_cast<size_t>(i) >= count(key))
      failf(file_, "{} is {}, but the file has {} {}", what, i, count(key), key);
    return static_cast<size_t>(i);
  }

  void index_list(const json& v, const char* key, const std::string& what) const {
    if (!v.is_array()) failf(file_, "{} must be an array of indices", what);
    for (const json& e : v) index(e, key, what);
  }

  void check_buffer_view(size_t i) {
    const json& v = object("bufferViews", i);
    const std::string what = fmt::format("bufferView {}", i);
    if (!v.contains("buffer") || !v.contains("byteLength")) failf(file_, "{} lacks 'buffer' or 'byteLength'", what);
    const size_t b = index(v["buffer"], "buffers", what + " 'buffer'");
    const json& buffer = object("buffers", b);
    if (!buffer.contains("byteLength")) failf(file_, "buffer {} has no 'byteLength'", b);
    const int64_t buffer_bytes = integer(buffer["byteLength"], fmt::format("buffer {} 'byteLength'", b), 1);
    const int64_t offset = optional_integer(v, "byteOffset", what, 0);
    const int64_t length = integer(v["byteLength"], what + " 'byteLength'", 1);
    if (offset + length > buffer_bytes)
      failf(file_, "{} (bytes {} to {}) runs past the end of buffer {} ({} bytes)", what, offset, offset + length, b,
            buffer_bytes);
    if (v.contains("byteStride")) {
      const int64_t stride = integer(v["byteStride"], what + " 'byteStride'");
      if (stride < 4 || stride > 252 || stride % 4 != 0)
        failf(file_, "{} has a byteStride of {}; glTF allows a multiple of 4 from 4 to 252", what, stride);
    }
  }

  void check_accessor(size_t i) {
    const json& a = object("accessors", i);
    const std::string what = fmt::format("accessor {}", i);
    if (!a.contains("componentType") || !a.contains("count") || !a.contains("type"))
      failf(file_, "{} lacks 'componentType', 'count' or 'type'", what);
    const int64_t ct = integer(a["componentType"], what + " 'componentType'");
    const int bytes = component_bytes(ct);
    if (bytes == 0) failf(file_, "{} has componentType {}, which glTF does not define", what, ct);
    const std::string type = a["type"].is_string() ? a["type"].get<std::string>() : a["type"].dump();
    const int comps = type_components(type);
    if (comps == 0) failf(file_, "{} has type {}, which glTF does not define", what, type);
    const int64_t n = integer(a["count"], what + " 'count'", 1);
    if (!a.contains("bufferView")) return;  // all zeros (or sparse): nothing to read past
    const size_t vi = index(a["bufferView"], "bufferViews", what + " 'bufferView'");
    const json& view = j_["bufferViews"][vi];
    const int64_t offset = optional_integer(a, "byteOffset", what, 0);
    if (offset % bytes != 0) failf(file_, "{} starts at byte {}, not a multiple of its component size {}", what, offset, bytes);
    const int64_t element = static_cast<int64_t>(bytes) * comps;
    const int64_t stride = view.contains("byteStride") ? view["byteStride"].get<int64_t>() : element;
    if (stride < element)
      failf(file_, "{} has elements of {} bytes, but its bufferView {} steps {} bytes", what, element, vi, stride);
    const int64_t end = offset + stride * (n - 1) + element;
    const int64_t view_bytes = view["byteLength"].get<int64_t>();
    if (end > view_bytes)
      failf(file_, "{} ({} elements of {} bytes, stride {}) needs {} bytes of bufferView {}, which has {}", what, n, element,
            stride, end, vi, view_bytes);
  }

  // glTF forbids a byteStride on the bufferView of a primitive's indices. Parts that are not
  // there or not of the right type are left to the checks after this one.
  void check_index_views() const {
    for (size_t m = 0; m < count("meshes"); ++m) {
      const json& mesh = j_["meshes"][m];
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
      for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
        const json& prim = mesh["primitives"][p];
        if (!prim.is_object() || !prim.contains("indices")) continue;
        const std::string where = fmt::format("mesh {} primitive {} indices", m, p);
        const json& a = j_["accessors"][index(prim["indices"], "accessors", where)];
        if (!a.is_object() || !a.contains("bufferView")) continue;
        const size_t vi = index(a["bufferView"], "bufferViews", where + " bufferView");
        if (j_["bufferViews"][vi].contains("byteStride"))
          failf(file_, "{}: bufferView {} has a byteStride; glTF forbids one on index data", where, vi);
      }
    }
  }

  // The accessor `v` of a primitive's `role`, which must have one of the allowed types.
  void check_role(const json& v, const std::string& role, const std::string& where, const std::string& type,
                  std::initializer_list<int64_t> types) const {
    const size_t i = index(v, "accessors", where + " " + role);
    const json& a = j_["accessors"][i];
    const int64_t ct = a["componentType"].get<int64_t>();
    bool ok = a["type"] == type;
    bool known = false;
    for (int64_t t : types) known = known || t == ct;
    if (!ok || !known)
      failf(file_, "{} {} is accessor {} of type {} and componentType {}; glTF requires {} of {}", where, role, i,
            a["type"].dump(), ct, type, type == "VEC3" ? "FLOAT (5126)" : type == "SCALAR" ? "5121, 5123 or 5125" : "5126, 5121 or 5123");
  }

  void check_mesh(size_t m) {
    const json& mesh = object("meshes", m);
    if (!mesh.contains("primitives") || !mesh["primitives"].is_array())
      failf(file_, "mesh {} has no 'primitives' array", m);
    for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
      const json& prim = mesh["primitives"][p];
      const std::string where = fmt::format("mesh {} primitive {}", m, p);
      if (!prim.is_object() || !prim.contains("attributes") || !prim["attributes"].is_object())
        failf(file_, "{} has no 'attributes' object", where);
      for (const auto& [name, v] : prim["attributes"].items()) {
        if (name == "POSITION") check_role(v, name, where, "VEC3", {5126});
        else if (name.rfind("TEXCOORD_", 0) == 0) {
          check_role(v, name, where, "VEC2", {5126, 5121, 5123});
          // Integer coordinates are fractions of their range: without 'normalized' they would be
          // read as 0..255 or 0..65535.
          const json& a = j_["accessors"][v.get<size_t>()];
          if (a["componentType"] != 5126 && a.value("normalized", false) != true)
            failf(file_, "{} {} is accessor {} of integers without \"normalized\": true", where, name, v.get<size_t>());
        }
        else if (name.rfind("COLOR_", 0) == 0) {
          // Vertex colours multiply the base colour: VEC3 or VEC4, floats or normalized integers.
          const size_t i = index(v, "accessors", where + " " + name);
          const json& a = j_["accessors"][i];
          const int64_t ct = a["componentType"].get<int64_t>();
          if ((a["type"] != "VEC3" && a["type"] != "VEC4") || (ct != 5126 && ct != 5121 && ct != 5123))
            failf(file_, "{} {} is accessor {} of type {} and componentType {}; glTF requires VEC3 or VEC4 of 5126, "
                         "5121 or 5123", where, name, i, a["type"].dump(), ct);
          if (ct != 5126 && a.value("normalized", false) != true)
            failf(file_, "{} {} is accessor {} of integers without \"normalized\": true", where, name, i);
        }
        else index(v, "accessors", where + " " + name);
      }
      if (prim.contains("indices")) check_role(prim["indices"], "indices", where, "SCALAR", {5121, 5123, 5125});
    }
  }

  // A fixed-size array of finite numbers.
  void numbers(const json& v, size_t n, const std::string& what) const {
    if (!v.is_array() || v.size() != n) failf(file_, "{} must be an array of {} numbers, not {}", what, n, short_dump(v));
    for (const json& e : v)
      if (!e.is_number() || !std::isfinite(e.get<double>()))
        failf(file_, "{} must be an array of {} finite numbers, not {}", what, n, short_dump(v));
  }

  static std::string short_dump(const json& v) {
    std::string s = v.dump();
    return s.size() > 80 ? s.substr(0, 77) + "..." : s;
  }

  void check_node(size_t n) {
    const json& node = object("nodes", n);
    const std::string what = fmt::format("node {}", n);
    if (node.contains("mesh")) index(node["mesh"], "meshes", what + " 'mesh'");
    if (node.contains("children")) index_list(node["children"], "nodes", what + " 'children'");
    if (node.contains("matrix")) numbers(node["matrix"], 16, what + " 'matrix'");
    if (node.contains("translation")) numbers(node["translation"], 3, what + " 'translation'");
    if (node.contains("scale")) numbers(node["scale"], 3, what + " 'scale'");
    if (node.contains("rotation")) {
      numbers(node["rotation"], 4, what + " 'rotation'");
      double len2 = 0;
      for (const json& e : node["rotation"]) len2 += e.get<double>() * e.get<double>();
      // assimp turns the quaternion into a matrix without normalising it: a length off 1 scales
      // and shears the node. 1e-3 lets through rounding of float exporters.
      if (std::abs(std::sqrt(len2) - 1) > 1e-3)
        failf(file_, "{} 'rotation' {} is not a unit quaternion (length {:.4g})", what, node["rotation"].dump(),
              std::sqrt(len2));
    }
  }

  // glTF's nodes form disjoint trees, whose roots are the scenes' nodes: a node with two parents
  // would be drawn twice, a cycle would send the importer's walk down the hierarchy into endless
  // recursion, and so would a deep chain (assimp's recursive walk overflowed its stack at 30,000).
  // One pass from the roots, O(nodes).
  void check_tree() const {
    const size_t n = count("nodes");
    std::vector<int64_t> parent(n, -1);
    for (size_t p = 0; p < n; ++p) {
      if (!j_["nodes"][p].contains("children")) continue;
      for (const json& c : j_["nodes"][p]["children"]) {
        const auto ci = c.get<size_t>();
        if (parent[ci] == static_cast<int64_t>(p)) failf(file_, "node {} lists child {} twice", p, ci);
        if (parent[ci] >= 0) failf(file_, "node {} is a child of both node {} and node {}; glTF nodes form trees", ci, parent[ci], p);
        parent[ci] = static_cast<int64_t>(p);
      }
    }
    for (size_t s = 0; s < count("scenes"); ++s)
      if (const json& sc = j_["scenes"][s]; sc.is_object() && sc.contains("nodes"))
        for (const json& r : sc["nodes"])
          if (const auto ri = r.get<size_t>(); parent[ri] >= 0)
            failf(file_, "scene {} lists node {} as a root, but it is a child of node {}", s, ri, parent[ri]);
    // Depth first from every node without a parent; a node never reached lies on a cycle.
    std::vector<bool> reached(n, false);
    std::vector<std::pair<size_t, size_t>> stack;  // (node, depth)
    for (size_t root = 0; root < n; ++root) {
      if (parent[root] >= 0) continue;
      stack.emplace_back(root, 1);
      while (!stack.empty()) {
        const auto [at, depth] = stack.back();
        stack.pop_back();
        reached[at] = true;
        if (depth > kMaxNodeDepth)
          failf(file_, "node {} lies {} levels deep; texel reads node hierarchies of up to {} levels", at, depth,
                kMaxNodeDepth);
        if (j_["nodes"][at].contains("children"))
          for (const json& c : j_["nodes"][at]["children"]) stack.emplace_back(c.get<size_t>(), depth + 1);
      }
    }
    for (size_t i = 0; i < n; ++i)
      if (!reached[i]) failf(file_, "node {} is its own ancestor (the node hierarchy has a cycle)", i);
  }

  const json& j_;
  fs::path file_;
};

// The tokens of an OBJ line after its keyword.
std::vector<std::string_view> obj_tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

// An OBJ's vertex lines and face sizes. assimp reads "v abc" as a vertex of zeros and then reports
// "vertex index out of range", and it triangulates a face by ear clipping in quadratic time (one
// face of 300,000 corners took 110 s). A "\\" at a line's end continues it.
void check_obj_lines(const fs::path& file) {
  const std::string text = read_file(file);
  std::string logical;
  size_t line = 0, logical_line = 0;
  for (size_t at = 0; at < text.size();) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string_view physical(text.data() + at, end - at);
    at = end + 1;
    if (logical.empty()) logical_line = line + 1;
    ++line;
    if (!physical.empty() && physical.back() == '\r') physical.remove_suffix(1);
    if (!physical.empty() && physical.back() == '\\') {
      logical.append(physical.substr(0, physical.size() - 1)).push_back(' ');
      if (at < text.size()) continue;
    } else {
      logical.append(physical);
    }
    std::string current = std::move(logical);
    logical.clear();
    if (const size_t hash = current.find('#'); hash != std::string::npos) current.resize(hash);  // a comment
    const std::vector<std::string_view> tok = obj_tokens(current);
    if (tok.empty()) continue;
    if (tok[0] == "f" && tok.size() - 1 > static_cast<size_t>(kMaxObjFaceCorners))
      failf(file, "line {}: a face of {} corners; texel reads faces of up to {} (assimp triangulates a face in time "
            "quadratic in its corners)", logical_line, tok.size() - 1, kMaxObjFaceCorners);
    if (tok[0] == "v" || tok[0] == "vt" || tok[0] == "vn") {
      const size_t need = tok[0] == "vt" ? 1 : 3;
      if (tok.size() - 1 < need)
        failf(file, "line {}: '{}' needs {} numbers, it has {}", logical_line, tok[0], need, tok.size() - 1);
      for (size_t k = 1; k < tok.size(); ++k) {
        const std::string number(tok[k]);
        char* stop = nullptr;
        std::strtod(number.c_str(), &stop);
        if (stop != number.c_str() + number.size())
          failf(file, "line {}: '{}' is not a number (in a '{}' line)", logical_line, number, tok[0]);
      }
    }
  }
}

}  // namespace

void check_scene_file(const fs::path& file) {
  const std::string ext = lower_extension(file);
  if (ext == ".obj") {
    check_obj_lines(file);
  } else if (ext == ".gltf") {
    const json j = parse_json_text(read_file(file), file);
    if (!j.is_object()) fail(file, "a glTF file must hold a JSON object");
    if (!j.contains("asset") || !j["asset"].is_object()) fail(file, "not glTF: no 'asset' object");
    const auto& v = j["asset"].contains("version") ? j["asset"]["version"] : json();
    if (!v.is_string() || v.get<std::string>().rfind("2.", 0) != 0)
      fail(file, "texel reads glTF 2.x; 'asset.version' is " + (v.is_string() ? v.get<std::string>() : v.dump()));
    check_required_extensions(j, file);
    GltfChecker(j, file).run();
  } else if (ext == ".glb") {
    const std::string bytes = read_file(file);
    auto u32 = [&](size_t at) {
      uint32_t x = 0;
      for (int i = 3; i >= 0; --i) x = (x << 8) | static_cast<unsigned char>(bytes[at + static_cast<size_t>(i)]);
      return x;
    };
    if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) fail(file, "not a GLB file, or cut short (no 20-byte 'glTF' header and JSON chunk)");
    if (u32(4) != 2) failf(file, "texel reads GLB version 2; this file says {}", u32(4));
    if (u32(8) > bytes.size())
      failf(file, "truncated: the header gives {} bytes, the file has {}", u32(8), bytes.size());
    if (u32(16) != 0x4E4F534Au || u32(12) == 0 || u32(12) > bytes.size() - 20)
      fail(file, "the GLB's first chunk is not a JSON chunk of a length within the file");
    const json j = parse_json_text(bytes.substr(20, u32(12)), file);
    if (!j.is_object() || !j.contains("asset")) fail(file, "the GLB's JSON is not a glTF object (no 'asset')");
    check_required_extensions(j, file);
    GltfChecker(j, file).run();
  }
}

}  // namespace texel::synth
