// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/cad/step_test_util.h"

#include <BRepAdaptor_Curve.hxx>
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBuilderAPI_MakeEdge.hxx>
#include <BRepBuilderAPI_Transform.hxx>
#include <BRepFilletAPI_MakeChamfer.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <STEPControl_Writer.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Shape.hxx>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace waymark::cad::testing {
namespace {

void Write(const TopoDS_Shape& shape, const std::filesystem::path& path, const std::string& unit) {
  // The writer's statistics would fill the test log.
  Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
  STEPControl_Writer writer;
  Interface_Static::SetCVal("write.step.unit", unit.c_str());
  const IFSelect_ReturnStatus transferred = writer.Transfer(shape, STEPControl_AsIs);
  const IFSelect_ReturnStatus written = writer.Write(path.string().c_str());
  Interface_Static::SetCVal("write.step.unit", "MM");
  if (transferred != IFSelect_RetDone || written != IFSelect_RetDone) {
    throw std::runtime_error("OCCT could not write " + path.string());
  }
}

}  // namespace

void WriteTestPartStep(const std::filesystem::path& path, const TestPartSpec& spec) {
  const Eigen::Vector3d& lo = spec.box_min_mm;
  const Eigen::Vector3d& hi = spec.box_max_mm;
  TopoDS_Shape shape =
      BRepPrimAPI_MakeBox(gp_Pnt(lo.x(), lo.y(), lo.z()), gp_Pnt(hi.x(), hi.y(), hi.z())).Shape();
  if (spec.hole_radius_mm > 0.0) {
    // Through: from below the bottom to above the top; blind: from the hole's floor up.
    const double bottom = spec.hole_depth_mm > 0.0 ? hi.z() - spec.hole_depth_mm : lo.z() - 1.0;
    const double height = hi.z() + 1.0 - bottom;
    const gp_Ax2 start(gp_Pnt(0.0, 0.0, bottom), gp_Dir(0.0, 0.0, 1.0));
    const TopoDS_Shape tool = BRepPrimAPI_MakeCylinder(start, spec.hole_radius_mm, height).Shape();
    BRepAlgoAPI_Cut cut(shape, tool);
    if (!cut.IsDone()) throw std::runtime_error("OCCT cut failed");
    shape = cut.Shape();
    if (spec.chamfer_mm > 0.0) {
      BRepFilletAPI_MakeChamfer chamfer(shape);
      for (TopExp_Explorer e(shape, TopAbs_EDGE); e.More(); e.Next()) {
        const TopoDS_Edge& edge = TopoDS::Edge(e.Current());
        const BRepAdaptor_Curve curve(edge);
        if (curve.GetType() == GeomAbs_Circle &&
            std::abs(curve.Circle().Location().Z() - hi.z()) < 1e-9) {
          chamfer.Add(spec.chamfer_mm, edge);
          break;
        }
      }
      chamfer.Build();
      if (!chamfer.IsDone()) throw std::runtime_error("OCCT chamfer failed");
      shape = chamfer.Shape();
    }
  }
  if (spec.boss_radius_mm > 0.0) {
    const gp_Ax2 base(gp_Pnt(20.0, 10.0, hi.z()), gp_Dir(0.0, 0.0, 1.0));
    const TopoDS_Shape boss = BRepPrimAPI_MakeCylinder(base, spec.boss_radius_mm, 5.0).Shape();
    BRepAlgoAPI_Fuse fuse(shape, boss);
    if (!fuse.IsDone()) throw std::runtime_error("OCCT fuse failed");
    shape = fuse.Shape();
  }
  if (spec.tilt_deg != 0.0) {
    gp_Trsf rotation;
    rotation.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0)),
                         spec.tilt_deg * std::numbers::pi / 180.0);
    shape = BRepBuilderAPI_Transform(shape, rotation, true).Shape();
  }
  // OCCT's writer labels the numbers with write.step.unit but does not scale them: scale the
  // millimetre shape into the file's unit so that the file describes the same part.
  const double mm_per_unit = spec.unit == "M" ? 1000.0 : spec.unit == "INCH" ? 25.4 : 1.0;
  if (mm_per_unit != 1.0) {
    gp_Trsf scale;
    scale.SetScale(gp_Pnt(0, 0, 0), 1.0 / mm_per_unit);
    shape = BRepBuilderAPI_Transform(shape, scale, true).Shape();
  }
  Write(shape, path, spec.unit);
}

void WriteEdgeOnlyStep(const std::filesystem::path& path) {
  Write(BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, 0), gp_Pnt(10, 0, 0)).Shape(), path, "MM");
}

}  // namespace waymark::cad::testing
