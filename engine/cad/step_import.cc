// SPDX-License-Identifier: GPL-3.0-or-later
// STEP import through Open CASCADE: STEPControl_Reader, BRepMesh_IncrementalMesh with the stated
// chordal and angular tolerances, and the triangles of every face (BRep_Tool::Triangulation) in
// the face's location, with reversed faces flipped so that every triangle winds outwards.
// The only file of Waymark that includes OCCT headers (they are large and stay private).

#include "engine/cad/step_import.h"

#include <BRepBndLib.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::cad::detail {
namespace {

// OCCT's reader prints its own warnings to stdout (through the default messenger); the CLI's
// stdout is machine-readable (--json), so the printers go once, before the first read.
void SilenceOcctMessagesOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    const Handle(Message_Messenger)& messenger = Message::DefaultMessenger();
    messenger->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
  });
}

// OCCT's own checks throw Standard_Failure (not a std::exception).
std::string FailureText(const Standard_Failure& failure) {
  const char* text = failure.GetMessageString();
  std::string out = failure.DynamicType()->Name();
  if (text != nullptr && *text != '\0') out += std::string(": ") + text;
  return out;
}

}  // namespace

double MetresPerStepUnit(const std::string& name) {
  std::string n;
  for (const char c : name) n += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (n.find("INCH") != std::string::npos) return 0.0254;
  if (n.find("FOOT") != std::string::npos || n.find("FEET") != std::string::npos) return 0.3048;
  if (n.find("MICRON") != std::string::npos) return 1e-6;
  if (n.find("METRE") == std::string::npos && n.find("METER") == std::string::npos) return 0.0;
  if (n.find("NANO") != std::string::npos) return 1e-9;
  if (n.find("MICRO") != std::string::npos) return 1e-6;
  if (n.find("MILLI") != std::string::npos) return 1e-3;
  if (n.find("CENTI") != std::string::npos) return 1e-2;
  if (n.find("DECI") != std::string::npos) return 1e-1;
  if (n.find("KILO") != std::string::npos) return 1e3;
  return 1.0;
}

StepTriangles ReadStepTriangles(const std::filesystem::path& path, double chordal_tolerance_mm,
                                double angular_tolerance_deg, std::int64_t max_triangles,
                                double max_extent_m) {
  Require(chordal_tolerance_mm > 0.0 && angular_tolerance_deg > 0.0, "tolerances must be > 0");
  SilenceOcctMessagesOnce();
  const std::string file = "STEP file '" + path.string() + "'";
  StepTriangles out;
  try {
    STEPControl_Reader reader;
    const IFSelect_ReturnStatus status = reader.ReadFile(path.string().c_str());
    if (status != IFSelect_RetDone) {
      ThrowBadInput(file + " cannot be read as STEP (ISO 10303-21): Open CASCADE reports status " +
                    std::to_string(static_cast<int>(status)) +
                    "; expected a STEP AP203/AP214/AP242 file exported from the CAD program");
    }
    // Transfer in millimetres (OCCT's default, set here so that nothing global changes it; the
    // model exists only after ReadFile). SystemLengthUnit() below is what the shape's lengths
    // are in, as mm per unit.
    reader.SetSystemLengthUnit(1.0);
    TColStd_SequenceOfAsciiString length_units, angle_units, solid_angle_units;
    reader.FileUnits(length_units, angle_units, solid_angle_units);
    if (!length_units.IsEmpty()) {
      out.file_unit = length_units.First().ToCString();
      const double m = MetresPerStepUnit(out.file_unit);
      out.metres_per_file_unit = m > 0.0 ? m : 0.001;
    } else {
      out.file_unit = "MILLIMETRE";  // what the reader assumes without a unit
    }
    if (reader.NbRootsForTransfer() <= 0) {
      ThrowBadInput(file + " contains no shape (no product or shape representation to " +
                    "transfer); expected the part as a solid or a closed shell");
    }
    reader.TransferRoots();
    const TopoDS_Shape shape = reader.OneShape();
    if (shape.IsNull()) {
      ThrowBadInput(file + " contains no shape that Open CASCADE can transfer; expected the " +
                    "part as a solid or a closed shell");
    }
    const double mm_per_shape_unit = reader.SystemLengthUnit();
    Require(mm_per_shape_unit > 0.0, "OCCT reported a non-positive system length unit");
    const double m_per_shape_unit = MFromMm(mm_per_shape_unit);

    Bnd_Box box;
    BRepBndLib::AddOptimal(shape, box, Standard_False, Standard_False);
    if (!box.IsVoid()) {
      Standard_Real x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
      box.Get(x0, y0, z0, x1, y1, z1);
      out.shape_extent_m = std::max({x1 - x0, y1 - y0, z1 - z0}) * m_per_shape_unit;
      if (out.shape_extent_m > max_extent_m) {
        out.too_large_to_mesh = true;
        return out;
      }
    }
    // Deflection in the shape's unit (mm); absolute, not relative to the edge size.
    const BRepMesh_IncrementalMesh mesher(shape, chordal_tolerance_mm / mm_per_shape_unit,
                                          Standard_False, RadFromDeg(angular_tolerance_deg),
                                          Standard_False);
    (void)mesher;
    for (TopExp_Explorer explorer(shape, TopAbs_FACE); explorer.More(); explorer.Next()) {
      const TopoDS_Face& face = TopoDS::Face(explorer.Current());
      ++out.faces;
      TopLoc_Location location;
      const Handle(Poly_Triangulation)& triangulation = BRep_Tool::Triangulation(face, location);
      if (triangulation.IsNull() || triangulation->NbTriangles() == 0) {
        ++out.faces_without_triangulation;
        continue;
      }
      if (static_cast<std::int64_t>(out.triangles.size()) + triangulation->NbTriangles() >
          max_triangles) {
        ThrowBadInput(file + " tessellates into more than the limit of " +
                      std::to_string(max_triangles) + " triangles at a chordal tolerance of " +
                      std::to_string(chordal_tolerance_mm) +
                      " mm; raise the tolerance (--chordal-mm) or simplify the part");
      }
      const gp_Trsf transform = location.Transformation();
      const auto base = static_cast<std::uint32_t>(out.vertices.size());
      for (Standard_Integer i = 1; i <= triangulation->NbNodes(); ++i) {
        const gp_Pnt p = triangulation->Node(i).Transformed(transform);
        out.vertices.emplace_back(p.X() * m_per_shape_unit, p.Y() * m_per_shape_unit,
                                  p.Z() * m_per_shape_unit);
      }
      // A face's triangles wind with its surface's natural normal; a reversed face's outward
      // side is the other one.
      const bool reversed = face.Orientation() == TopAbs_REVERSED;
      for (Standard_Integer i = 1; i <= triangulation->NbTriangles(); ++i) {
        Standard_Integer a = 0, b = 0, c = 0;
        triangulation->Triangle(i).Get(a, b, c);
        if (reversed) std::swap(b, c);
        out.triangles.push_back({base + static_cast<std::uint32_t>(a - 1),
                                 base + static_cast<std::uint32_t>(b - 1),
                                 base + static_cast<std::uint32_t>(c - 1)});
      }
    }
  } catch (const Standard_Failure& failure) {
    ThrowBadInput(file + " could not be read or tessellated: Open CASCADE reports " +
                  FailureText(failure) + "; check the file in the CAD program and export it again");
  }
  if (out.faces == 0) {
    ThrowBadInput(file + " has no faces (only points, curves or an empty shape); expected the " +
                  "part as a solid or a closed shell");
  }
  if (out.triangles.empty()) {
    ThrowBadInput(file + ": none of its " + std::to_string(out.faces) +
                  " faces could be tessellated; check the file in the CAD program");
  }
  return out;
}

}  // namespace waymark::cad::detail
