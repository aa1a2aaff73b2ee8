// SPDX-License-Identifier: GPL-3.0-or-later
// Shape model files and their cache (shape_model.h): the cache key, the versioned binary format
// (magic, version, sizes checked against the file, FNV-1a checksum; little-endian) and
// LoadOrCreateShapeModel's atomic write (temporary file + rename).
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/detection/shape_model.h"

namespace waymark::detection {
namespace {

// ---- hashing and binary files ---------------------------------------------------------------

std::uint64_t Fnv1a(const void* data, std::size_t size,
                    std::uint64_t hash = 1469598103934665603ull) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= bytes[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string Hex(std::uint64_t value) {
  static const char* digits = "0123456789abcdef";
  std::string text(16, '0');
  for (int i = 15; i >= 0; --i) {
    text[i] = digits[value & 15];
    value >>= 4;
  }
  return text;
}

constexpr char kMagic[8] = {'W', 'M', 'S', 'B', 'M', 'D', 'L', '\x1a'};
constexpr std::uint32_t kFormatVersion = 1;
static_assert(std::endian::native == std::endian::little, "model files are little-endian");

class Writer {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.append(p, sizeof(T));
  }
  void PutString(const std::string& text) {
    Put(static_cast<std::uint32_t>(text.size()));
    bytes_.append(text);
  }
  void PutRaw(const void* data, std::size_t size) {
    bytes_.append(static_cast<const char*>(data), size);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t begin, std::size_t end, std::string file)
      : bytes_(bytes), pos_(begin), end_(end), file_(std::move(file)) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    Need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  double Finite() {
    const double value = Get<double>();
    if (!std::isfinite(value)) Fail("a value is not finite");
    return value;
  }
  // A count of items of item_size bytes each that must fit in the rest of the file.
  std::uint32_t Count(std::size_t item_size) {
    const auto count = Get<std::uint32_t>();
    if (item_size > 0 && count > (end_ - pos_) / item_size) Fail("a count exceeds the file size");
    return count;
  }
  std::string GetString() {
    const std::uint32_t size = Count(1);
    std::string text = bytes_.substr(pos_, size);
    pos_ += size;
    return text;
  }
  void GetRaw(void* out, std::size_t size) {
    Need(size);
    std::memcpy(out, bytes_.data() + pos_, size);
    pos_ += size;
  }
  bool AtEnd() const { return pos_ == end_; }
  [[noreturn]] void Fail(const std::string& what) const {
    ThrowBadInput(file_ + ": not a valid Waymark shape model (" + what +
                  "); delete it and create the model again");
  }

 private:
  void Need(std::size_t size) {
    if (end_ - pos_ < size) Fail("truncated");
  }
  const std::string& bytes_;
  std::size_t pos_;
  std::size_t end_;
  std::string file_;
};

void PutOptions(Writer& w, const ShapeModelOptions& o) {
  const PoseRange& r = o.range;
  for (const double v :
       {r.longitude_min_deg, r.longitude_max_deg, r.latitude_min_deg, r.latitude_max_deg,
        r.distance_min_m, r.distance_max_m, r.roll_min_deg, r.roll_max_deg})
    w.Put(v);
  w.Put(static_cast<std::int32_t>(o.pyramid_levels));
  w.Put(o.min_face_angle_deg);
  w.Put(o.min_contrast);
  w.Put(static_cast<std::int32_t>(o.min_points_per_level));
  w.Put(o.view_step_px);
  w.Put(o.distance_step_px);
  w.Put(o.merge_similarity);
  w.Put(static_cast<std::int32_t>(o.max_points_per_view));
}

ShapeModelOptions GetOptions(Reader& r) {
  ShapeModelOptions o;
  PoseRange& p = o.range;
  for (double* v :
       {&p.longitude_min_deg, &p.longitude_max_deg, &p.latitude_min_deg, &p.latitude_max_deg,
        &p.distance_min_m, &p.distance_max_m, &p.roll_min_deg, &p.roll_max_deg})
    *v = r.Finite();
  o.pyramid_levels = r.Get<std::int32_t>();
  o.min_face_angle_deg = r.Finite();
  o.min_contrast = r.Finite();
  o.min_points_per_level = r.Get<std::int32_t>();
  o.view_step_px = r.Finite();
  o.distance_step_px = r.Finite();
  o.merge_similarity = r.Finite();
  o.max_points_per_view = r.Get<std::int32_t>();
  return o;
}

std::string Describe(const ShapeModelOptions& o) {
  std::ostringstream text;
  text.precision(17);
  const PoseRange& r = o.range;
  text << "lon " << r.longitude_min_deg << ' ' << r.longitude_max_deg << " lat "
       << r.latitude_min_deg << ' ' << r.latitude_max_deg << " dist " << r.distance_min_m << ' '
       << r.distance_max_m << " roll " << r.roll_min_deg << ' ' << r.roll_max_deg << " levels "
       << o.pyramid_levels << " face " << o.min_face_angle_deg << " contrast " << o.min_contrast
       << " minpts " << o.min_points_per_level << " step " << o.view_step_px << " dstep "
       << o.distance_step_px << " merge " << o.merge_similarity << " maxpts "
       << o.max_points_per_view
       // The view sampling rule (2: directions at most 3° apart, shape_model.cc): models cached
       // under an older rule are rebuilt.
       << " sampling 2";
  return text.str();
}

[[noreturn]] void ThrowFileError(const std::string& what, const std::filesystem::path& path) {
  throw EnvironmentError(EnvironmentKind::kFileSystem,
                         "cannot " + what + " shape model file '" + path.string() +
                             "'; check that the directory exists and is writable");
}

}  // namespace

std::string ShapeModelKey(const std::string& cad_fingerprint, const CameraModel& camera,
                          const ShapeModelOptions& options) {
  std::ostringstream text;
  text.precision(17);
  text << "format " << kFormatVersion << " cad " << cad_fingerprint << " camera " << camera.width()
       << 'x' << camera.height();
  for (const double p : camera.Parameters()) text << ' ' << p;
  text << ' ' << Describe(options);
  const std::string description = text.str();
  return "sbm-" + Hex(Fnv1a(description.data(), description.size()));
}

// ---- files ----------------------------------------------------------------------------------

void SaveShapeModel(const ShapeModel& model, const std::filesystem::path& path) {
  Writer w;
  w.PutRaw(kMagic, sizeof(kMagic));
  w.Put(kFormatVersion);
  w.PutString(model.key);
  w.PutString(model.cad_fingerprint);
  w.Put(static_cast<std::int32_t>(model.camera.width()));
  w.Put(static_cast<std::int32_t>(model.camera.height()));
  for (const double p : model.camera.Parameters()) w.Put(p);
  PutOptions(w, model.options);
  for (int i = 0; i < 3; ++i) w.Put(model.reference_object_m[i]);
  w.Put(model.build_seconds);
  w.Put(static_cast<std::uint32_t>(model.views.size()));
  for (const ShapeView& view : model.views) {
    const Eigen::Matrix4d m = view.camera_from_object.matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) w.Put(m(r, c));
    w.Put(view.longitude_deg);
    w.Put(view.latitude_deg);
    w.Put(view.distance_m);
    w.Put(static_cast<std::int32_t>(view.hierarchy_level));
    w.Put(static_cast<std::int32_t>(view.parent));
    w.Put(static_cast<std::uint32_t>(view.levels.size()));
    for (const auto& level : view.levels) {
      w.Put(static_cast<std::uint32_t>(level.size()));
      static_assert(sizeof(ModelPoint) == 4 * sizeof(float));
      w.PutRaw(level.data(), level.size() * sizeof(ModelPoint));
    }
    w.Put(static_cast<std::uint32_t>(view.children.size()));
    for (const int child : view.children) w.Put(static_cast<std::int32_t>(child));
  }
  w.Put(static_cast<std::uint32_t>(model.roots.size()));
  for (const int root : model.roots) w.Put(static_cast<std::int32_t>(root));
  const std::uint64_t checksum = Fnv1a(w.bytes().data(), w.bytes().size());
  w.Put(checksum);

  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) ThrowFileError("write", path);
  out.write(w.bytes().data(), static_cast<std::streamsize>(w.bytes().size()));
  out.close();
  if (!out) ThrowFileError("write", path);
}

ShapeModel LoadShapeModel(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) ThrowFileError("read", path);
  const std::streamoff size = in.tellg();
  if (size < 0) ThrowFileError("read", path);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) ThrowFileError("read", path);
  const std::string name = path.string();
  constexpr std::size_t kHeader = sizeof(kMagic) + sizeof(std::uint32_t);
  if (bytes.size() < kHeader + sizeof(std::uint64_t) ||
      std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    ThrowBadInput(name +
                  ": not a Waymark shape model file (wrong magic); expected a .wsm file "
                  "written by Waymark");
  }
  Reader header(bytes, sizeof(kMagic), kHeader, name);
  const auto version = header.Get<std::uint32_t>();
  if (version != kFormatVersion) {
    ThrowBadInput(name + ": shape model format version " + std::to_string(version) +
                  ", this Waymark reads version " + std::to_string(kFormatVersion) +
                  "; create the model again");
  }
  const std::size_t payload_end = bytes.size() - sizeof(std::uint64_t);
  std::uint64_t stored_checksum = 0;
  std::memcpy(&stored_checksum, bytes.data() + payload_end, sizeof(stored_checksum));
  if (Fnv1a(bytes.data(), payload_end) != stored_checksum)
    header.Fail("checksum mismatch: the file is damaged or truncated");

  Reader r(bytes, kHeader, payload_end, name);
  ShapeModel model;
  model.key = r.GetString();
  model.cad_fingerprint = r.GetString();
  const auto width = r.Get<std::int32_t>();
  const auto height = r.Get<std::int32_t>();
  std::vector<double> parameters(CameraModel::kParameterCount);
  for (double& p : parameters) p = r.Finite();
  try {
    model.camera = CameraModel::FromParameters(width, height, parameters);
  } catch (const std::invalid_argument& e) {
    r.Fail(std::string("camera: ") + e.what());
  }
  model.options = GetOptions(r);
  const std::vector<std::string> problems = model.options.Validate();
  if (!problems.empty()) r.Fail("options: " + problems.front());
  for (int i = 0; i < 3; ++i) model.reference_object_m[i] = r.Finite();
  model.build_seconds = r.Finite();
  const std::uint32_t view_count = r.Count(12 * sizeof(double));
  model.views.resize(view_count);
  for (ShapeView& view : model.views) {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d translation;
    for (int row = 0; row < 3; ++row) {
      for (int c = 0; c < 3; ++c) rotation(row, c) = r.Finite();
      translation[row] = r.Finite();
    }
    if (!((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm() < 1e-6) ||
        !(rotation.determinant() > 0.0))
      r.Fail("a view's rotation is not a rotation");
    view.camera_from_object = Pose(rotation, translation);
    view.longitude_deg = r.Finite();
    view.latitude_deg = r.Finite();
    view.distance_m = r.Finite();
    view.hierarchy_level = r.Get<std::int32_t>();
    view.parent = r.Get<std::int32_t>();
    const std::uint32_t level_count = r.Count(sizeof(std::uint32_t));
    if (level_count != static_cast<std::uint32_t>(model.options.pyramid_levels))
      r.Fail("a view's level count differs from pyramid_levels");
    view.levels.resize(level_count);
    for (auto& level : view.levels) {
      const std::uint32_t points = r.Count(sizeof(ModelPoint));
      level.resize(points);
      r.GetRaw(level.data(), points * sizeof(ModelPoint));
      for (const ModelPoint& p : level) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.dx) ||
            !std::isfinite(p.dy))
          r.Fail("a model point is not finite");
      }
    }
    const std::uint32_t child_count = r.Count(sizeof(std::int32_t));
    view.children.resize(child_count);
    for (int& child : view.children) child = r.Get<std::int32_t>();
  }
  const std::uint32_t root_count = r.Count(sizeof(std::int32_t));
  model.roots.resize(root_count);
  for (int& root : model.roots) root = r.Get<std::int32_t>();
  if (!r.AtEnd()) r.Fail("unexpected data after the model");

  // The hierarchy must be a forest: parents and children agree, roots have no parent.
  const int n = static_cast<int>(model.views.size());
  for (int i = 0; i < n; ++i) {
    const ShapeView& view = model.views[i];
    if (view.hierarchy_level < 0 || view.hierarchy_level >= model.options.pyramid_levels)
      r.Fail("a view's hierarchy level is out of range");
    if (view.parent != -1) {
      if (view.parent < 0 || view.parent >= n ||
          model.views[view.parent].hierarchy_level != view.hierarchy_level + 1)
        r.Fail("a view's parent is out of range");
      const auto& siblings = model.views[view.parent].children;
      if (std::find(siblings.begin(), siblings.end(), i) == siblings.end())
        r.Fail("a view's parent does not list it");
    }
    for (const int child : view.children) {
      if (child < 0 || child >= n || model.views[child].parent != i)
        r.Fail("a view's child is out of range");
    }
  }
  if (model.roots.empty() && n > 0) r.Fail("no root views");
  for (const int root : model.roots) {
    if (root < 0 || root >= n || model.views[root].parent != -1) r.Fail("a root is not a root");
  }
  return model;
}

ShapeModel LoadOrCreateShapeModel(const std::filesystem::path& cache_dir, const cad::Mesh& mesh,
                                  const std::string& cad_fingerprint, const CameraModel& camera,
                                  const ShapeModelOptions& options, ProgressSink& progress,
                                  const CancellationToken& cancel) {
  ThrowIfProblems("shape model options", options.Validate());
  const std::string key = ShapeModelKey(cad_fingerprint, camera, options);
  const std::filesystem::path path = cache_dir / (key + ".wsm");
  std::error_code error;
  if (std::filesystem::exists(path, error)) {
    try {
      ShapeModel model = LoadShapeModel(path);
      if (model.key == key) {
        progress.Report(1.0, "loaded from the cache");
        return model;
      }
    } catch (const BadInput&) {
      // A damaged cache file is rebuilt (and replaced below).
    }
  }
  ShapeModel model = CreateShapeModel(mesh, cad_fingerprint, camera, options, progress, cancel);
  std::filesystem::create_directories(cache_dir, error);
  if (error) ThrowFileError("create the directory for the", cache_dir);
  // Written under a unique temporary name and renamed, so a reader never sees half a file.
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path temporary =
      cache_dir / (key + ".wsm.tmp-" + std::to_string(std::random_device{}()) + "-" +
                   std::to_string(counter.fetch_add(1)));
  try {
    SaveShapeModel(model, temporary);
  } catch (...) {
    std::filesystem::remove(temporary, error);
    throw;
  }
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    ThrowFileError("store", path);
  }
  return model;
}

}  // namespace waymark::detection
