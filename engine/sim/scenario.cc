// SPDX-License-Identifier: GPL-3.0-or-later
// The scenario file: one walk over the Scenario struct serves reading (with checks), writing,
// validation and the schema table, so the four never disagree about a field.
#include "engine/sim/scenario.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/baseline_markers.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::sim {
namespace {

using Json = nlohmann::ordered_json;

std::string FormatNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

// A rule a number must satisfy; Check returns "" or the broken rule ("must be > 0").
struct Rule {
  enum Kind { kAny, kPositive, kNonNegative, kRange, kAtLeast } kind = kAny;
  double lo = 0.0;
  double hi = 0.0;
  std::string Check(double v) const {
    if (!std::isfinite(v)) return "must be a finite number";
    switch (kind) {
      case kAny:
        return "";
      case kPositive:
        return v > 0.0 ? "" : "must be > 0";
      case kNonNegative:
        return v >= 0.0 ? "" : "must be >= 0";
      case kRange:
        return v >= lo && v <= hi
                   ? ""
                   : "must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]";
      case kAtLeast:
        return v >= lo ? "" : "must be >= " + FormatNumber(lo);
    }
    return "";
  }
  std::string Describe() const {
    switch (kind) {
      case kAny:
        return "";
      case kPositive:
        return "> 0";
      case kNonNegative:
        return ">= 0";
      case kRange:
        return "[" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]";
      case kAtLeast:
        return ">= " + FormatNumber(lo);
    }
    return "";
  }
};
Rule Any() { return {}; }
Rule Positive() { return {Rule::kPositive}; }
Rule NonNegative() { return {Rule::kNonNegative}; }
Rule Range(double lo, double hi) { return {Rule::kRange, lo, hi}; }

struct SchemaRow {
  std::string path, type, default_value, unit, meaning;
};

struct WalkContext {
  std::vector<std::string> problems;
  std::vector<SchemaRow> rows;
};

enum class Mode { kRead, kWrite, kValidate, kSchema };

class Walker {
 public:
  Walker(Mode mode, const Json* in, Json* out, std::string path, WalkContext* ctx)
      : mode_(mode), in_(in), out_(out), path_(std::move(path)), ctx_(ctx) {
    if (mode_ == Mode::kRead && in_ != nullptr && !in_->is_object()) {
      Problem(path_.empty() ? "(top level)" : path_, "must be a JSON object");
      in_ = nullptr;
    }
  }

  void Number(const char* key, double& v, Rule rule, const char* unit, const char* meaning) {
    Leaf(key, "number", FormatNumber(v), unit, Join(meaning, rule.Describe()), [&](const Json& j) {
      if (!j.is_number()) return TypeProblem(key, "a number", j);
      v = j.get<double>();
      CheckNumber(key, v, rule);
    });
    if (mode_ == Mode::kWrite) (*out_)[key] = v;
    if (mode_ == Mode::kValidate) CheckNumber(key, v, rule);
  }

  void Integer(const char* key, int& v, Rule rule, const char* unit, const char* meaning) {
    Leaf(key, "integer", std::to_string(v), unit, Join(meaning, rule.Describe()),
         [&](const Json& j) {
           if (!j.is_number_integer()) return TypeProblem(key, "an integer", j);
           const auto x = j.get<long long>();
           if (x < -1000000000LL || x > 1000000000LL) {
             return Problem(Path(key), "is out of range, got " + j.dump());
           }
           v = static_cast<int>(x);
           CheckNumber(key, v, rule);
         });
    if (mode_ == Mode::kWrite) (*out_)[key] = v;
    if (mode_ == Mode::kValidate) CheckNumber(key, v, rule);
  }

  void Seed(const char* key, std::uint64_t& v, const char* meaning) {
    Leaf(key, "integer", std::to_string(v), "", meaning, [&](const Json& j) {
      if (!j.is_number_unsigned()) return TypeProblem(key, "an integer >= 0", j);
      v = j.get<std::uint64_t>();
    });
    if (mode_ == Mode::kWrite) (*out_)[key] = v;
  }

  void Bool(const char* key, bool& v, const char* meaning) {
    Leaf(key, "boolean", v ? "true" : "false", "", meaning, [&](const Json& j) {
      if (!j.is_boolean()) return TypeProblem(key, "true or false", j);
      v = j.get<bool>();
    });
    if (mode_ == Mode::kWrite) (*out_)[key] = v;
  }

  void String(const char* key, std::string& v, bool non_empty, const char* meaning) {
    Leaf(key, "string", "\"" + v + "\"", "", meaning, [&](const Json& j) {
      if (!j.is_string()) return TypeProblem(key, "a string", j);
      v = j.get<std::string>();
      if (non_empty && v.empty()) Problem(Path(key), "must not be empty");
    });
    if (mode_ == Mode::kWrite) (*out_)[key] = v;
    if (mode_ == Mode::kValidate && non_empty && v.empty()) Problem(Path(key), "must not be empty");
  }

  template <typename E>
  void Enum(const char* key, E& v, const std::vector<std::pair<std::string, E>>& names,
            const char* meaning) {
    std::string current, all;
    for (const auto& [name, value] : names) {
      if (value == v) current = name;
      all += (all.empty() ? "" : ", ") + name;
    }
    Leaf(key, "string", "\"" + current + "\"", "", Join(meaning, "one of " + all),
         [&](const Json& j) {
           if (!j.is_string()) return TypeProblem(key, "a string (one of " + all + ")", j);
           for (const auto& [name, value] : names) {
             if (name == j.get<std::string>()) {
               v = value;
               return;
             }
           }
           Problem(Path(key), "must be one of " + all + ", got " + j.dump());
         });
    if (mode_ == Mode::kWrite) (*out_)[key] = current;
  }

  void Vector3(const char* key, Eigen::Vector3d& v, double scale, const char* unit,
               const char* meaning) {
    const Eigen::Vector3d shown = v / scale;
    const std::string def = "[" + FormatNumber(shown.x()) + ", " + FormatNumber(shown.y()) + ", " +
                            FormatNumber(shown.z()) + "]";
    Leaf(key, "[3 numbers]", def, unit, meaning, [&](const Json& j) {
      Eigen::Vector3d parsed;
      if (ReadTriple(Path(key), j, parsed)) v = parsed * scale;
    });
    if (mode_ == Mode::kWrite) (*out_)[key] = Json::array({shown.x(), shown.y(), shown.z()});
  }

  void PoseField(const char* key, Pose& pose, const char* meaning) {
    const Vector6d p = pose.ToXyzMmEulerDeg();
    const std::string def = "xyz_mm [" + FormatNumber(p[0]) + ", " + FormatNumber(p[1]) + ", " +
                            FormatNumber(p[2]) + "], abg_deg [" + FormatNumber(p[3]) + ", " +
                            FormatNumber(p[4]) + ", " + FormatNumber(p[5]) + "]";
    Leaf(key, "pose", def, "mm, deg",
         Join(meaning, "{\"xyz_mm\": [x, y, z], \"abg_deg\": [a, b, g]}, R = Rx(a) Ry(b) Rz(g)"),
         [&](const Json& j) {
           if (!j.is_object()) return TypeProblem(key, "an object {xyz_mm, abg_deg}", j);
           Vector6d q = p;
           bool ok = true;
           for (auto it = j.begin(); it != j.end(); ++it) {
             Eigen::Vector3d t;
             if (it.key() == "xyz_mm") {
               if (ReadTriple(Path(key) + ".xyz_mm", it.value(), t))
                 q.head<3>() = t;
               else
                 ok = false;
             } else if (it.key() == "abg_deg") {
               if (ReadTriple(Path(key) + ".abg_deg", it.value(), t))
                 q.tail<3>() = t;
               else
                 ok = false;
             } else {
               Problem(Path(key) + "." + it.key(), "unknown field (expected xyz_mm, abg_deg)");
               ok = false;
             }
           }
           if (ok) pose = Pose::FromXyzMmEulerDeg(q);
         });
    if (mode_ == Mode::kWrite) {
      (*out_)[key] = Json{{"xyz_mm", {p[0], p[1], p[2]}}, {"abg_deg", {p[3], p[4], p[5]}}};
    }
  }

  void Object(const char* key, const char* meaning, const std::function<void(Walker&)>& body) {
    if (mode_ == Mode::kSchema) {
      ctx_->rows.push_back({Path(key), "object", "", "", meaning});
      Walker child(mode_, nullptr, nullptr, Path(key), ctx_);
      body(child);
      return;
    }
    if (mode_ == Mode::kWrite) {
      Json& slot = (*out_)[key];
      slot = Json::object();
      Walker child(mode_, nullptr, &slot, Path(key), ctx_);
      body(child);
      return;
    }
    const Json* sub = Consume(key);
    if (mode_ == Mode::kRead && sub == nullptr) return;  // keep defaults
    Walker child(mode_, sub, nullptr, Path(key), ctx_);
    body(child);
    child.Finish();
  }

  template <typename T>
  void Array(const char* key, std::vector<T>& items, const T& element_default, const char* meaning,
             const std::function<void(Walker&, T&)>& body) {
    const std::string path = Path(key);
    if (mode_ == Mode::kSchema) {
      ctx_->rows.push_back({path, "array", std::to_string(items.size()) + " entries", "", meaning});
      T element = element_default;
      Walker child(mode_, nullptr, nullptr, path + "[]", ctx_);
      body(child, element);
      return;
    }
    if (mode_ == Mode::kWrite) {
      Json& slot = (*out_)[key];
      slot = Json::array();
      for (auto& item : items) {
        Json element = Json::object();
        Walker child(mode_, nullptr, &element,
                     path + "[" + std::to_string(&item - items.data()) + "]", ctx_);
        body(child, item);
        slot.push_back(std::move(element));
      }
      return;
    }
    if (mode_ == Mode::kValidate) {
      for (std::size_t i = 0; i < items.size(); ++i) {
        Walker child(mode_, nullptr, nullptr, path + "[" + std::to_string(i) + "]", ctx_);
        body(child, items[i]);
      }
      return;
    }
    const Json* sub = Consume(key);
    if (sub == nullptr) return;
    if (!sub->is_array()) return TypeProblem(key, "an array", *sub);
    items.clear();
    for (std::size_t i = 0; i < sub->size(); ++i) {
      T element = element_default;
      Walker child(mode_, &(*sub)[i], nullptr, path + "[" + std::to_string(i) + "]", ctx_);
      body(child, element);
      child.Finish();
      items.push_back(std::move(element));
    }
  }

  // Reading: every key that was not consumed is an unknown field.
  void Finish() {
    if (mode_ != Mode::kRead || in_ == nullptr) return;
    for (auto it = in_->begin(); it != in_->end(); ++it) {
      if (!consumed_.contains(it.key())) Problem(Path(it.key().c_str()), "unknown field");
    }
  }

  void Problem(const std::string& path, const std::string& message) {
    ctx_->problems.push_back(path + ": " + message);
  }
  std::string Path(const char* key) const {
    return path_.empty() ? std::string(key) : path_ + "." + key;
  }
  Mode mode() const { return mode_; }

 private:
  static std::string Join(const char* meaning, const std::string& extra) {
    if (extra.empty()) return meaning;
    return std::string(meaning) + " (" + extra + ")";
  }

  const Json* Consume(const char* key) {
    if (in_ == nullptr) return nullptr;
    consumed_.insert(key);
    const auto it = in_->find(key);
    return it == in_->end() ? nullptr : &*it;
  }

  template <typename F>
  void Leaf(const char* key, const char* type, const std::string& def, const char* unit,
            const std::string& meaning, F&& read) {
    if (mode_ == Mode::kSchema) {
      ctx_->rows.push_back({Path(key), type, def, unit, meaning});
      return;
    }
    if (mode_ != Mode::kRead) return;
    if (const Json* j = Consume(key)) read(*j);
  }

  void TypeProblem(const char* key, const std::string& expected, const Json& j) {
    Problem(Path(key), "must be " + expected + ", got " + j.dump());
  }

  void CheckNumber(const char* key, double v, const Rule& rule) {
    const std::string broken = rule.Check(v);
    if (!broken.empty()) Problem(Path(key), broken + ", got " + FormatNumber(v));
  }

  bool ReadTriple(const std::string& path, const Json& j, Eigen::Vector3d& out) {
    if (!j.is_array() || j.size() != 3) {
      Problem(path, "must be an array of 3 numbers, got " + j.dump());
      return false;
    }
    for (int k = 0; k < 3; ++k) {
      if (!j[static_cast<std::size_t>(k)].is_number()) {
        Problem(path, "must be an array of 3 numbers, got " + j.dump());
        return false;
      }
      out[k] = j[static_cast<std::size_t>(k)].get<double>();
      if (!std::isfinite(out[k])) {
        Problem(path, "must hold finite numbers, got " + j.dump());
        return false;
      }
    }
    return true;
  }

  Mode mode_;
  const Json* in_;
  Json* out_;
  std::string path_;
  WalkContext* ctx_;
  std::set<std::string> consumed_;
};

void WalkDistortion(Walker& w, Distortion& d) {
  w.Number("k1", d.k1, Any(), "", "radial distortion coefficient (normalized coordinates)");
  w.Number("k2", d.k2, Any(), "", "radial distortion coefficient");
  w.Number("k3", d.k3, Any(), "", "radial distortion coefficient");
  w.Number("p1", d.p1, Any(), "", "tangential distortion coefficient");
  w.Number("p2", d.p2, Any(), "", "tangential distortion coefficient");
}

void WalkCamera(Walker& w, CameraOptions& c) {
  w.Integer("width_px", c.width_px, Range(16, 20000), "px", "sensor columns");
  w.Integer("height_px", c.height_px, Range(16, 20000), "px", "sensor rows");
  w.Number("pixel_size_um", c.pixel_size_um, Range(0.1, 1000), "µm", "pixel pitch (square)");
  w.Number("focal_length_mm", c.focal_length_mm, Positive(), "mm",
           "lens focal length; fx = fy = focal length / pixel size");
  w.Number("f_number", c.f_number, Range(0.5, 64), "", "aperture f-number");
  w.Number("focus_distance_mm", c.focus_distance_mm, Positive(), "mm",
           "distance of the plane in focus (must exceed the focal length)");
  w.Number("principal_offset_x_px", c.principal_offset_x_px, Any(), "px",
           "principal point minus sensor centre, u");
  w.Number("principal_offset_y_px", c.principal_offset_y_px, Any(), "px",
           "principal point minus sensor centre, v");
  w.Object("distortion", "Brown–Conrady coefficients as in engine/camera/camera_model.h",
           [&](Walker& d) { WalkDistortion(d, c.distortion); });
}

void WalkPlate(Walker& w, pattern::CalibrationPlateOptions& p) {
  w.Integer("rows", p.rows, Range(2, 100), "", "mark rows");
  w.Integer("cols", p.cols, Range(2, 100), "", "mark columns");
  w.Number("pitch_mm", p.pitch_mm, Positive(), "mm", "distance between mark centres");
  w.Number("mark_diameter_mm", p.mark_diameter_mm, Positive(), "mm", "mark diameter");
  w.Number("frame_size_mm", p.frame_size_mm, Positive(), "mm",
           "distance between the frame corners P0..P3");
  w.Number("frame_width_mm", p.frame_width_mm, Positive(), "mm", "width of the dark frame");
  w.Number("margin_mm", p.margin_mm, NonNegative(), "mm", "light border outside the frame");
  w.Number("light_reflectance", p.light_reflectance, Range(0, 1), "", "plate background");
  w.Number("dark_reflectance", p.dark_reflectance, Range(0, 1), "", "marks and frame");
  w.Number("tolerance_mm", p.tolerance_mm, NonNegative(), "mm",
           "± manufacturing tolerance between two features");
}

void WalkChessboard(Walker& w, pattern::ChessboardOptions& b) {
  w.Integer("squares_x", b.squares_x, Range(3, 100), "", "squares along x");
  w.Integer("squares_y", b.squares_y, Range(3, 100), "",
            "squares along y (of the same parity as squares_x, the board looks the same turned "
            "by 180 degrees)");
  w.Number("square_mm", b.square_mm, Positive(), "mm", "side of one square");
  w.Number("margin_mm", b.margin_mm, NonNegative(), "mm", "light border around the squares");
  w.Number("light_reflectance", b.light_reflectance, Range(0, 1), "", "light squares and border");
  w.Number("dark_reflectance", b.dark_reflectance, Range(0, 1), "", "dark squares");
  w.Number("tolerance_mm", b.tolerance_mm, NonNegative(), "mm",
           "± print tolerance between two corners");
}

void WalkCharuco(Walker& w, pattern::CharucoOptions& b) {
  w.Integer("squares_x", b.squares_x, Range(3, 100), "", "squares along x");
  w.Integer("squares_y", b.squares_y, Range(3, 100), "", "squares along y");
  w.Number("square_mm", b.square_mm, Positive(), "mm", "side of one square");
  w.Number("marker_mm", b.marker_mm, Positive(), "mm",
           "side of each ArUco marker (smaller than square_mm)");
  w.String("dictionary", b.dictionary, true,
           "OpenCV predefined dictionary, e.g. DICT_4X4_50 or DICT_APRILTAG_36h11");
  w.Number("margin_mm", b.margin_mm, NonNegative(), "mm", "light border around the squares");
  w.Number("light_reflectance", b.light_reflectance, Range(0, 1), "", "light squares and border");
  w.Number("dark_reflectance", b.dark_reflectance, Range(0, 1), "", "dark squares and markers");
  w.Number("tolerance_mm", b.tolerance_mm, NonNegative(), "mm",
           "± print tolerance between two corners");
}

// The file names of the pattern kinds, the one list the walk and PatternKindName use.
const std::vector<std::pair<std::string, PatternKind>>& PatternKindNames() {
  static const std::vector<std::pair<std::string, PatternKind>> kNames = {
      {"calibration_plate", PatternKind::kCalibrationPlate},
      {"square_marker", PatternKind::kSquareMarker},
      {"test_pattern", PatternKind::kTestPattern},
      {"uniform", PatternKind::kUniform},
      {"chessboard", PatternKind::kChessboard},
      {"charuco", PatternKind::kCharuco},
      {"fpm", PatternKind::kFpm},
      {"apriltag", PatternKind::kAprilTag},
      {"aruco", PatternKind::kAruco},
      {"qrcm", PatternKind::kQrcm}};
  return kNames;
}

void WalkPattern(Walker& w, PatternPlacement& p) {
  w.String("name", p.name, true, "unique name (ground truth key)");
  w.Enum<PatternKind>("kind", p.kind, PatternKindNames(), "what is printed on the plane");
  w.PoseField("world_from_plane", p.world_from_plane,
              "true pose of the pattern plane (pattern in z = 0, visible side +z)");
  w.Object("plate", "kind calibration_plate: HALCON-style circle-mark plate",
           [&](Walker& c) { WalkPlate(c, p.plate); });
  w.Object("chessboard", "kind chessboard: chessboard calibration board",
           [&](Walker& c) { WalkChessboard(c, p.chessboard); });
  w.Object("charuco", "kind charuco: ChArUco calibration board (OpenCV 4.6 aruco layout)",
           [&](Walker& c) { WalkCharuco(c, p.charuco); });
  w.Integer("marker_id", p.marker_id, Range(0, 1000000), "",
            "kind square_marker: ARToolKit id (code table 0..999); fpm: 5..43 (centre "
            "sub-marker); apriltag: 0..586 (tag36h11); aruco: 0..size-1 of the dictionary "
            "(DICT_4X4_50: 49, DICT_5X5_100: 99, DICT_6X6_250: 249); qrcm: 0..99999 (the id "
            "CodeX carries)");
  w.Number("marker_size_mm", p.marker_size_mm, Positive(), "mm",
           "marker kinds: side of the dark square (apriltag, aruco: of the black border; the "
           "printed tag adds its white quiet zone)");
  w.Number("marker_tolerance_mm", p.marker_tolerance_mm, NonNegative(), "mm",
           "marker kinds: ± print tolerance between two features");
  w.String("family", p.family, true, "kind apriltag: AprilTag family (tag36h11)");
  w.String("dictionary", p.dictionary, true,
           "kind aruco: OpenCV ArUco dictionary (DICT_4X4_50, DICT_5X5_100 or DICT_6X6_250, "
           "the ones the ArUco detector reads)");
  w.Number("test_size_mm", p.test_size_mm, Positive(), "mm", "kind test_pattern: side");
  w.Number("size_x_mm", p.size_x_mm, Positive(), "mm", "kind uniform: size along x");
  w.Number("size_y_mm", p.size_y_mm, Positive(), "mm", "kind uniform: size along y");
  w.Number("reflectance", p.reflectance, Range(0, 1), "", "kind uniform: reflectance");
}

void WalkPart(Walker& w, PartPlacement& p) {
  w.String("name", p.name, true, "unique name (ground truth key)");
  w.String("cad_model", p.cad_model, true,
           "CAD mesh given to algorithms: file (STL/OBJ/PLY, relative to the scenario file) or "
           "builtin:demo_cad / builtin:demo_real");
  w.String("real_model", p.real_model, true,
           "mesh the renderer draws (the real part, differs from the CAD model)");
  w.Number("metres_per_unit", p.metres_per_unit, Positive(), "m", "size of one file unit");
  w.PoseField("world_from_object", p.world_from_object, "true pose of the part");
  w.Number("reflectance", p.reflectance, Range(0, 1), "", "Lambertian albedo");
}

void WalkLight(Walker& w, LightOptions& l) {
  w.Enum<LightKind>("kind", l.kind,
                    {{"directional", LightKind::kDirectional}, {"point", LightKind::kPoint}},
                    "light type");
  w.Vector3("direction", l.direction, 1.0, "", "directional: direction towards the light (world)");
  w.Vector3("position_mm", l.position_m, 1e-3, "mm", "point: position (world)");
  w.Number("intensity", l.intensity, NonNegative(), "",
           "irradiance on a surface facing the light (point light: at 1 m)");
}

void WalkScenario(Walker& w, Scenario& s) {
  w.Seed("seed", s.seed, "seed of every random draw (tolerances, noise, robot, docking)");
  w.Object("cameras", "the stereo rig", [&](Walker& r) {
    r.Object("left", "left camera (the camera frame CCS)",
             [&](Walker& c) { WalkCamera(c, s.rig.left); });
    r.Object("right", "right camera", [&](Walker& c) { WalkCamera(c, s.rig.right); });
    r.PoseField("left_from_right", s.rig.left_from_right,
                "the right camera in the left camera frame (thesis Table 9, ^{c1}T_{c2})");
    r.PoseField("flange_from_camera", s.rig.flange_from_camera,
                "hand-eye: left camera in the flange frame (inverse of Table 34's ^cT_f)");
  });
  w.Object("noise", "sensor noise", [&](Walker& n) {
    n.Bool("enabled", s.noise.enabled, "false renders noiseless images (still 8-bit)");
    n.Number("read_noise_dn", s.noise.read_noise_dn, NonNegative(), "DN",
             "σ of the read noise at 0 dB gain");
    n.Bool("shot_noise", s.noise.shot_noise, "Poisson photon noise");
    n.Number("full_well_e", s.noise.full_well_e, Positive(), "e-",
             "electrons that reach 255 DN at 0 dB gain");
    n.Number("black_level_dn", s.noise.black_level_dn, Range(0, 255), "DN",
             "offset added to every pixel");
  });
  w.Object("exposure", "exposure and gain at start (CameraPair can change them)", [&](Walker& e) {
    e.Number("exposure_us", s.exposure.exposure_us, Range(1, 10000000), "µs", "exposure time");
    e.Number("gain_db", s.exposure.gain_db, Range(0, 48), "dB", "analogue gain");
    e.Number("electrons_per_us", s.exposure.electrons_per_us, Positive(), "e-/µs",
             "photo-electrons per µs from a white Lambertian surface under unit irradiance");
  });
  w.Object("render", "renderer settings", [&](Walker& r) {
    r.Integer("coarse_step_px", s.render.coarse_step_px, Range(1, 2), "px",
              "corner samples are traced every N px where a 2 x 2 cell is uniform and "
              "interpolated inside it; 2 may miss features narrower than ~3 px");
    r.Integer("edge_samples_per_axis", s.render.edge_samples_per_axis, Range(2, 16), "",
              "pixels whose corner samples disagree get N scanlines of N segments, each "
              "region transition located by bisection");
    r.Number("agreement", s.render.agreement, Range(0, 1), "",
             "corner samples closer than this (radiance) count as agreeing");
    r.Bool("defocus", s.render.defocus, "thin-lens defocus blur per depth");
    r.Bool("shadows", s.render.shadows, "meshes cast shadows");
    r.Integer("threads", s.render.threads, Range(0, 256), "", "0: all hardware threads");
  });
  w.Array<LightOptions>("lights", s.lights, LightOptions{}, "light sources",
                        [](Walker& l, LightOptions& light) { WalkLight(l, light); });
  w.Number("ambient", s.ambient, NonNegative(), "", "ambient irradiance");
  w.Object("workstation", "the workstation (world frame = workstation frame)", [&](Walker& ws) {
    ws.Number("table_size_x_mm", s.workstation.table_size_x_mm, Positive(), "mm",
              "table top size along x (centred on the origin, z = 0)");
    ws.Number("table_size_y_mm", s.workstation.table_size_y_mm, Positive(), "mm",
              "table top size along y");
    ws.Number("table_reflectance", s.workstation.table_reflectance, Range(0, 1), "",
              "table top reflectance");
    ws.Array<PatternPlacement>("patterns", s.workstation.patterns, PatternPlacement{},
                               "planar patterns: plates, markers, test targets",
                               [](Walker& p, PatternPlacement& item) { WalkPattern(p, item); });
    ws.Array<PartPlacement>("parts", s.workstation.parts, PartPlacement{}, "CAD parts",
                            [](Walker& p, PartPlacement& item) { WalkPart(p, item); });
  });
  w.PoseField("view_world_from_camera", s.world_from_camera_view,
              "left camera pose used when no robot pose is given");
  w.PoseField("world_from_base", s.world_from_base, "nominal docking pose of the robot base");
  w.Object("robot", "true-vs-nominal robot (engine/sim/robot_options.h)", [&](Walker& r) {
    RobotErrorOptions& o = s.robot;
    r.Number("joint_zero_offset_sigma_deg", o.joint_zero_offset_sigma_deg, NonNegative(), "deg",
             "encoder zero offset of joints 1-3, σ");
    r.Number("wrist_zero_offset_sigma_deg", o.wrist_zero_offset_sigma_deg, NonNegative(), "deg",
             "encoder zero offset of joints 4-6, σ");
    r.Number("link_length_sigma_mm", o.link_length_sigma_mm, NonNegative(), "mm",
             "DH a and d errors per link, σ");
    r.Number("link_twist_sigma_deg", o.link_twist_sigma_deg, NonNegative(), "deg",
             "DH alpha error per link, σ");
    r.Number("wrist_axis_tilt_sigma_deg", o.wrist_axis_tilt_sigma_deg, NonNegative(), "deg",
             "tilt of the joint-6 axis about the flange origin, σ");
    r.Number("joint_elasticity_deg_per_nm", o.joint_elasticity_deg_per_nm, NonNegative(), "deg/Nm",
             "joint 2-4 deflection under gravity torque");
    r.Number("payload_kg", o.payload_kg, Range(0, 10), "kg",
             "camera pair, mount and gripper at the flange");
    r.Number("payload_com_mm", o.payload_com_mm, NonNegative(), "mm",
             "payload centre of mass along flange z");
    r.Number("repeatability_mm", o.repeatability_mm, NonNegative(), "mm",
             "± bound of the per-move random error");
    r.Number("repeatability_deg", o.repeatability_deg, NonNegative(), "deg",
             "± bound of the per-move random rotation");
    r.Number("min_increment_mm", o.min_increment_mm, NonNegative(), "mm",
             "smaller Cartesian moves are ignored");
    r.Number("min_increment_deg", o.min_increment_deg, NonNegative(), "deg",
             "smaller rotations are ignored");
    r.Number("max_speed_m_s", o.max_speed_m_s, Positive(), "m/s", "Cartesian speed");
    r.Number("max_accel_m_s2", o.max_accel_m_s2, Positive(), "m/s^2", "Cartesian acceleration");
    r.Number("max_angular_speed_deg_s", o.max_angular_speed_deg_s, Positive(), "deg/s",
             "tool rotation speed of linear moves");
    r.Number("max_angular_accel_deg_s2", o.max_angular_accel_deg_s2, Positive(), "deg/s^2",
             "tool rotation acceleration");
    r.Number("max_joint_speed_deg_s", o.max_joint_speed_deg_s, Positive(), "deg/s",
             "joint speed of joint moves");
    r.Number("max_joint_accel_deg_s2", o.max_joint_accel_deg_s2, Positive(), "deg/s^2",
             "joint acceleration of joint moves");
    r.Number("settle_overhead_s", o.settle_overhead_s, NonNegative(), "s",
             "controller overhead per move");
    r.Number("vibration_amplitude_mm", o.vibration_amplitude_mm, NonNegative(), "mm",
             "flange vibration right after a move");
    r.Number("vibration_amplitude_deg", o.vibration_amplitude_deg, NonNegative(), "deg",
             "flange rotation vibration right after a move");
    r.Number("vibration_decay_s", o.vibration_decay_s, Positive(), "s",
             "vibration decay time constant");
    r.Number("vibration_frequency_hz", o.vibration_frequency_hz, Positive(), "Hz",
             "vibration frequency");
    r.Bool("perfect", o.perfect, "true: no geometry error, no noise, no vibration");
  });
  w.Object("docking", "mobile platform docking spread", [&](Walker& d) {
    d.Number("translation_spread_mm", s.docking.translation_spread_mm, NonNegative(), "mm",
             "± uniform in X and Y of the workstation frame");
    d.Number("rotation_spread_deg", s.docking.rotation_spread_deg, NonNegative(), "deg",
             "± uniform about the vertical axis");
    d.Number("tilt_spread_deg", s.docking.tilt_spread_deg, NonNegative(), "deg",
             "± uniform about X and Y (uneven floor)");
  });
}

// "must be in [first, last] for <what>, got id": the id check of the marker kinds.
void CheckMarkerId(const PatternPlacement& p, const std::string& path, int first, int last,
                   const std::string& what, std::vector<std::string>& problems) {
  if (p.marker_id >= first && p.marker_id <= last) return;
  problems.push_back(path + ".marker_id: kind " + PatternKindName(p.kind) + " (" + what +
                     ") has ids " + std::to_string(first) + ".." + std::to_string(last) + ", got " +
                     std::to_string(p.marker_id));
}

// The family / dictionary and id of the AprilTag, ArUco and QRCM kinds.
void MarkerKindChecks(const PatternPlacement& p, const std::string& path,
                      std::vector<std::string>& problems) {
  if (p.kind == PatternKind::kAprilTag) {
    const auto family = pattern::ParseAprilTagFamily(p.family);
    if (!family) {
      problems.push_back(path + ".family: unknown AprilTag family \"" + p.family +
                         "\" (supported: " + Join(pattern::AprilTagFamilyNames(), ", ") + ")");
    } else {
      CheckMarkerId(p, path, 0, pattern::AprilTagFamilySize(*family) - 1, p.family, problems);
    }
  }
  if (p.kind == PatternKind::kAruco) {
    const auto dictionary = pattern::ParseArucoDictionary(p.dictionary);
    if (!dictionary) {
      problems.push_back(
          path + ".dictionary: unknown or unsupported ArUco dictionary \"" + p.dictionary +
          "\" (supported: " + Join(pattern::SupportedArucoDictionaryNames(), ", ") + ")");
    } else {
      CheckMarkerId(p, path, 0, pattern::ArucoDictionarySize(*dictionary) - 1, p.dictionary,
                    problems);
    }
  }
  if (p.kind == PatternKind::kQrcm) {
    CheckMarkerId(p, path, 0, pattern::kQrcmMaxId, "the id CodeX carries", problems);
  }
  if (p.kind == PatternKind::kSquareMarker) {
    CheckMarkerId(p, path, 0, pattern::kArtmMaxId, "ARToolKit code table", problems);
  }
}

// Checks that span fields (the walk checks each field on its own).
void CrossChecks(const Scenario& s, std::vector<std::string>& problems) {
  const auto camera = [&](const char* side, const CameraOptions& c) {
    const std::string p = std::string("cameras.") + side + ".";
    if (c.focus_distance_mm <= c.focal_length_mm) {
      problems.push_back(p + "focus_distance_mm: must exceed focal_length_mm (" +
                         FormatNumber(c.focal_length_mm) + "), got " +
                         FormatNumber(c.focus_distance_mm));
    }
    if (std::abs(c.principal_offset_x_px) > c.width_px / 2.0 ||
        std::abs(c.principal_offset_y_px) > c.height_px / 2.0) {
      problems.push_back(p + "principal_offset_x_px: the principal point must lie in the image");
    }
    if (c.width_px > 0 && c.height_px > 0 && c.focal_length_mm > 0 && c.pixel_size_um > 0) {
      try {
        (void)c.Model();
      } catch (const std::invalid_argument& e) {
        problems.push_back(p + "distortion: " + e.what());
      }
    }
  };
  camera("left", s.rig.left);
  camera("right", s.rig.right);
  if (s.rig.left.width_px != s.rig.right.width_px ||
      s.rig.left.height_px != s.rig.right.height_px) {
    problems.push_back("cameras.right.width_px: both cameras must have the same size (left " +
                       std::to_string(s.rig.left.width_px) + "x" +
                       std::to_string(s.rig.left.height_px) + ", right " +
                       std::to_string(s.rig.right.width_px) + "x" +
                       std::to_string(s.rig.right.height_px) + ")");
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.workstation.patterns.size(); ++i) {
    const auto& p = s.workstation.patterns[i];
    const std::string path = "workstation.patterns[" + std::to_string(i) + "]";
    if (!names.insert(p.name).second) {
      problems.push_back(path + ".name: must be unique, got \"" + p.name + "\" twice");
    }
    if (p.kind == PatternKind::kCalibrationPlate) {
      for (const auto& problem : p.plate.Validate()) problems.push_back(path + ".plate." + problem);
    }
    if (p.kind == PatternKind::kChessboard) {
      for (const auto& problem : p.chessboard.Validate()) {
        problems.push_back(path + ".chessboard." + problem);
      }
    }
    if (p.kind == PatternKind::kCharuco) {
      for (const auto& problem : p.charuco.Validate()) {
        problems.push_back(path + ".charuco." + problem);
      }
    }
    MarkerKindChecks(p, path, problems);
    if (p.kind == PatternKind::kFpm && (p.marker_id < pattern::FpmGeometry::kFirstMarkerId ||
                                        p.marker_id > pattern::FpmMaxMarkerId())) {
      problems.push_back(path + ".marker_id: kind fpm needs " +
                         std::to_string(pattern::FpmGeometry::kFirstMarkerId) + ".." +
                         std::to_string(pattern::FpmMaxMarkerId()) + ", got " +
                         std::to_string(p.marker_id));
    }
  }
  for (std::size_t i = 0; i < s.workstation.parts.size(); ++i) {
    const auto& p = s.workstation.parts[i];
    if (!names.insert(p.name).second) {
      problems.push_back("workstation.parts[" + std::to_string(i) +
                         "].name: must be unique, got \"" + p.name + "\" twice");
    }
  }
  // The robot and docking options check themselves too (rules shared with their users).
  for (const auto& problem : s.robot.Validate()) problems.push_back("robot." + problem);
  for (const auto& problem : s.docking.Validate()) problems.push_back("docking." + problem);
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    if (s.lights[i].kind == LightKind::kDirectional && s.lights[i].direction.norm() < 1e-9) {
      problems.push_back("lights[" + std::to_string(i) + "].direction: must not be zero");
    }
  }
}

std::string JoinProblems(const std::string& source, const std::vector<std::string>& problems) {
  std::string message = source + ": " + std::to_string(problems.size()) +
                        (problems.size() == 1 ? " problem" : " problems") + " in the scenario:";
  for (const auto& p : problems) message += "\n  " + source + ": " + p;
  return message;
}

}  // namespace

std::string PatternKindName(PatternKind kind) {
  for (const auto& [name, value] : PatternKindNames()) {
    if (value == kind) return name;
  }
  return "unknown";
}

CameraModel CameraOptions::Model() const {
  Intrinsics k;
  const double pixel_mm = pixel_size_um * 1e-3;
  k.fx = focal_length_mm / pixel_mm;
  k.fy = k.fx;
  // Pixel centres at integers: the sensor centre is at ((w - 1) / 2, (h - 1) / 2).
  k.cx = (width_px - 1) / 2.0 + principal_offset_x_px;
  k.cy = (height_px - 1) / 2.0 + principal_offset_y_px;
  return CameraModel(width_px, height_px, k, distortion);
}

double CameraOptions::BlurDiameterPx(double z_m) const {
  // Object-space thin lens: a point at depth z spreads over fx * A * |1/s - 1/z| pixels,
  // A = f / N the aperture diameter, s the focus distance (the image-space form of Eq. 12).
  const double aperture_m = MFromMm(focal_length_mm) / f_number;
  const double fx_px = focal_length_mm / (pixel_size_um * 1e-3);
  return fx_px * aperture_m * std::abs(1.0 / MFromMm(focus_distance_mm) - 1.0 / z_m);
}

double CameraOptions::DepthOfFieldNearM() const {
  // Eq. 12: DoF = CD / (1 ± BS·I·(CD - f)/f²), blur spot BS = one pixel, I = f-number.
  const double cd = focus_distance_mm;
  const double f = focal_length_mm;
  const double bs = pixel_size_um * 1e-3;
  return MFromMm(cd / (1.0 + bs * f_number * (cd - f) / (f * f)));
}

double CameraOptions::DepthOfFieldFarM() const {
  const double cd = focus_distance_mm;
  const double f = focal_length_mm;
  const double bs = pixel_size_um * 1e-3;
  const double denominator = 1.0 - bs * f_number * (cd - f) / (f * f);
  return denominator > 0.0 ? MFromMm(cd / denominator) : std::numeric_limits<double>::infinity();
}

std::filesystem::path Scenario::ResolvePath(const std::string& file) const {
  const std::filesystem::path p(file);
  if (p.is_absolute() || base_directory.empty()) return p;
  return base_directory / p;
}

Scenario DefaultScenario() {
  Scenario s;
  s.rig.left.principal_offset_x_px = 6.2;
  s.rig.left.principal_offset_y_px = -3.8;
  s.rig.left.distortion = {-0.08, 0.12, 0.0, 2e-4, -1e-4};
  s.rig.right.principal_offset_x_px = -4.5;
  s.rig.right.principal_offset_y_px = 5.1;
  s.rig.right.distortion = {-0.075, 0.10, 0.0, -1.5e-4, 1.2e-4};
  Vector6d table9;
  table9 << 113.68, 0.18, 13.70, 359.63, 346.31, 359.71;
  s.rig.left_from_right = Pose::FromXyzMmEulerDeg(table9);
  Vector6d table34;
  table34 << 68.69, 124.6, -57.47, 11.26, 352.58, 1.87;
  s.rig.flange_from_camera = Pose::FromXyzMmEulerDeg(table34).inverse();
  s.lights.push_back(LightOptions{});
  // Demo workstation: the part with four markers around it, a calibration plate on a stand.
  Vector6d v;
  v << -57.0, 0.0, 470.0, 180.0, 0.0, 0.0;
  s.world_from_camera_view = Pose::FromXyzMmEulerDeg(v);
  v << 0.0, -650.0, 0.0, 0.0, 0.0, 90.0;
  s.world_from_base = Pose::FromXyzMmEulerDeg(v);
  PartPlacement part;
  part.name = "demo_part";
  part.cad_model = "builtin:demo_cad";
  part.real_model = "builtin:demo_real";
  v << -20.0, -10.0, 20.0, 0.0, 0.0, 10.0;
  part.world_from_object = Pose::FromXyzMmEulerDeg(v);
  s.workstation.parts.push_back(part);
  const double mx[4] = {-120.0, 120.0, 120.0, -120.0};
  const double my[4] = {-90.0, -90.0, 90.0, 90.0};
  for (int i = 0; i < 4; ++i) {
    PatternPlacement m;
    m.kind = PatternKind::kSquareMarker;
    m.marker_id = 5 + i;
    m.name = "marker_" + std::to_string(m.marker_id);
    v << mx[i], my[i], 1.0, 0.0, 0.0, 15.0 * i;
    m.world_from_plane = Pose::FromXyzMmEulerDeg(v);
    s.workstation.patterns.push_back(m);
  }
  PatternPlacement plate;
  plate.kind = PatternKind::kCalibrationPlate;
  plate.name = "plate_stand";
  v << -330.0, 0.0, 80.0, 0.0, 30.0, 90.0;
  plate.world_from_plane = Pose::FromXyzMmEulerDeg(v);
  s.workstation.patterns.push_back(plate);
  return s;
}

std::vector<std::string> ValidateScenario(const Scenario& scenario) {
  WalkContext ctx;
  Scenario copy = scenario;
  Walker w(Mode::kValidate, nullptr, nullptr, "", &ctx);
  WalkScenario(w, copy);
  if (ctx.problems.empty()) CrossChecks(scenario, ctx.problems);
  return ctx.problems;
}

Scenario ParseScenario(const std::string& json_text, const std::string& source_name,
                       const std::filesystem::path& base_directory) {
  Json j;
  try {
    j = Json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(source_name + ": not valid JSON: " + e.what());
  }
  Scenario s = DefaultScenario();
  WalkContext ctx;
  Walker w(Mode::kRead, &j, nullptr, "", &ctx);
  WalkScenario(w, s);
  w.Finish();
  if (ctx.problems.empty()) CrossChecks(s, ctx.problems);
  if (!ctx.problems.empty()) ThrowBadInput(JoinProblems(source_name, ctx.problems));
  s.base_directory = base_directory;
  return s;
}

Scenario LoadScenario(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read scenario file '" + path.string() + "'");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseScenario(buffer.str(), path.string(), path.parent_path());
}

std::string ScenarioToJson(const Scenario& scenario) {
  Json out = Json::object();
  WalkContext ctx;
  Scenario copy = scenario;
  Walker w(Mode::kWrite, nullptr, &out, "", &ctx);
  WalkScenario(w, copy);
  return out.dump(2) + "\n";
}

std::string ScenarioSchemaMarkdown() {
  WalkContext ctx;
  Scenario s = DefaultScenario();
  Walker w(Mode::kSchema, nullptr, nullptr, "", &ctx);
  WalkScenario(w, s);
  std::string md = "| field | type | default | unit | meaning |\n|---|---|---|---|---|\n";
  for (const auto& row : ctx.rows) {
    md += "| `" + row.path + "` | " + row.type + " | " + row.default_value + " | " + row.unit +
          " | " + row.meaning + " |\n";
  }
  return md;
}

void SetResolution(Scenario& scenario, int width_px, int height_px) {
  Require(width_px >= 16 && height_px >= 16, "resolution must be at least 16 x 16, got " +
                                                 std::to_string(width_px) + " x " +
                                                 std::to_string(height_px));
  for (CameraOptions* c : {&scenario.rig.left, &scenario.rig.right}) {
    const double aspect_old = static_cast<double>(c->width_px) / c->height_px;
    const double aspect_new = static_cast<double>(width_px) / height_px;
    Require(std::abs(aspect_new / aspect_old - 1.0) < 0.01,
            "resolution " + std::to_string(width_px) + " x " + std::to_string(height_px) +
                " changes the aspect ratio of " + std::to_string(c->width_px) + " x " +
                std::to_string(c->height_px) + " by more than 1 %");
    const double scale = static_cast<double>(c->width_px) / width_px;
    c->pixel_size_um *= scale;
    c->principal_offset_x_px /= scale;
    c->principal_offset_y_px /= scale;
    c->width_px = width_px;
    c->height_px = height_px;
  }
}

}  // namespace waymark::sim
