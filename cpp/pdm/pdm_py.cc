// Python bindings of sng_pdm: module sng._pdm (used by sng.eval.simulation). Names and argument
// names follow the C++; arrays are numpy (B, N) float64, the GIL is released while simulating.
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "collision/collision.h"
#include "collision/drivable_area.h"
#include "pdm/collision_metrics.h"
#include "pdm/idm.h"
#include "pdm/polyline.h"
#include "pdm/tracker.h"

namespace py = pybind11;

namespace sng::pdm {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

RowMatrix Matrix2d(const Array& a, const char* name) {
  if (a.ndim() != 2) {
    throw std::invalid_argument(std::string("reference.") + name +
                                " must be a 2-D array (B, N), got ndim " +
                                std::to_string(a.ndim()));
  }
  return Eigen::Map<const RowMatrix>(a.data(), a.shape(0), a.shape(1));
}

py::dict SimulateArrays(const Tracker& tracker, const Array& x, const Array& y, const Array& yaw,
                        const Array& speed, const Array& accel, const Array& curvature,
                        const Eigen::VectorXd& speed_mps,
                        const std::optional<Eigen::VectorXd>& accel_mps2,
                        const std::optional<Eigen::VectorXd>& steer_rad) {
  const Reference ref{Matrix2d(x, "x"),         Matrix2d(y, "y"),
                      Matrix2d(yaw, "yaw"),     Matrix2d(speed, "speed"),
                      Matrix2d(accel, "accel"), Matrix2d(curvature, "curvature")};
  States s;
  {
    py::gil_scoped_release release;
    const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(speed_mps.size());
    s = tracker.Simulate(ref, speed_mps, accel_mps2.value_or(zeros), steer_rad.value_or(zeros));
  }
  py::dict out;
  out["x"] = std::move(s.x);
  out["y"] = std::move(s.y);
  out["yaw"] = std::move(s.yaw);
  out["speed"] = std::move(s.speed);
  out["accel"] = std::move(s.accel);
  out["steer"] = std::move(s.steer);
  return out;
}

RowMatrix IdmRolloutArrays(double speed_mps, const Eigen::VectorXd& desired_speed_mps,
                           const Eigen::VectorXd& lateral_offsets_m, const Array& rear_s,
                           const Array& front_s, const Array& speed, const Array& lateral_m,
                           const Array& half_width_m, double stop_s, double front_m, double dt_s,
                           int num_steps, const IdmParams& params) {
  auto matrix = [](const Array& a, const char* name) {
    if (a.ndim() != 2) {
      throw std::invalid_argument(std::string("objects.") + name +
                                  " must be a 2-D array (O, N), got ndim " +
                                  std::to_string(a.ndim()));
    }
    return RowMatrix(Eigen::Map<const RowMatrix>(a.data(), a.shape(0), a.shape(1)));
  };
  const IdmObjects objects{matrix(rear_s, "rear_s"), matrix(front_s, "front_s"),
                           matrix(speed, "speed"), matrix(lateral_m, "lateral_m"),
                           matrix(half_width_m, "half_width_m")};
  py::gil_scoped_release release;
  return IdmRollout(speed_mps, desired_speed_mps, lateral_offsets_m, objects, stop_s, front_m, dt_s,
                    num_steps, params);
}

py::tuple ProjectPointsArrays(const Array& points, const Array& polyline) {
  auto rows2 = [](const Array& a, const char* name) {
    if (a.ndim() != 2 || a.shape(1) != 2) {
      throw std::invalid_argument(std::string(name) + " must have shape (N, 2), got ndim " +
                                  std::to_string(a.ndim()));
    }
    return Points2(Eigen::Map<const Points2>(a.data(), a.shape(0), 2));
  };
  const Points2 p = rows2(points, "points");
  const Points2 line = rows2(polyline, "polyline");
  Projection out;
  {
    py::gil_scoped_release release;
    out = ProjectPoints(p, line);
  }
  return py::make_tuple(std::move(out.s), std::move(out.lateral));
}

using BoolArray = py::array_t<bool, py::array::c_style | py::array::forcecast>;

std::string Shape(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

void RequireShape(const py::array& a, py::ssize_t ndim, py::ssize_t last, const char* name,
                  const char* expected) {
  if (a.ndim() != ndim || (last >= 0 && a.shape(ndim - 1) != last)) {
    throw std::invalid_argument(std::string(name) + " must have shape " + expected + ", got " +
                                Shape(a));
  }
}

collision::Box2 BoxRow(const double* p) { return collision::Box2{p[0], p[1], p[2], p[3], p[4]}; }

// (B, N, 5) -> [b][t] boxes.
std::vector<std::vector<collision::Box2>> BoxGrid(const Array& a, const char* name) {
  RequireShape(a, 3, 5, name, "(B, N, 5)");
  const auto rows = static_cast<size_t>(a.shape(0));
  const auto cols = static_cast<size_t>(a.shape(1));
  std::vector<std::vector<collision::Box2>> out(rows, std::vector<collision::Box2>(cols));
  const double* p = a.data();
  for (size_t i = 0; i < rows; ++i) {
    for (size_t t = 0; t < cols; ++t) out[i][t] = BoxRow(p + 5 * (i * cols + t));
  }
  return out;
}

collision::Box2 OneBox(const Array& a, const char* name) {
  RequireShape(a, 1, 5, name, "(5,) x, y, yaw, length, width");
  return BoxRow(a.data());
}

Eigen::MatrixXd Matrix(const Array& a, const char* name, const char* expected) {
  RequireShape(a, 2, -1, name, expected);
  return Eigen::Map<const RowMatrix>(a.data(), a.shape(0), a.shape(1));
}

std::vector<bool> Flags(const BoolArray& a, const char* name) {
  RequireShape(a, 1, -1, name, "(N,)");
  return std::vector<bool>(a.data(), a.data() + a.shape(0));
}

SceneGeometry MakeGeometry(const std::vector<Array>& drivable_area, const std::vector<Array>& lanes,
                           const BoolArray& lane_internal, double lane_half_width_m) {
  std::vector<std::vector<Eigen::Vector2d>> polygons(drivable_area.size());
  for (size_t i = 0; i < drivable_area.size(); ++i) {
    const std::string name = "drivable_area[" + std::to_string(i) + "]";
    RequireShape(drivable_area[i], 2, 2, name.c_str(), "(Q, 2)");
    const double* p = drivable_area[i].data();
    for (py::ssize_t k = 0; k < drivable_area[i].shape(0); ++k) {
      polygons[i].emplace_back(p[2 * k], p[2 * k + 1]);
    }
  }
  std::vector<Points2> lines(lanes.size());
  for (size_t i = 0; i < lanes.size(); ++i) {
    const std::string name = "lanes[" + std::to_string(i) + "]";
    RequireShape(lanes[i], 2, 2, name.c_str(), "(n, 2)");
    lines[i] = Eigen::Map<const Points2>(lanes[i].data(), lanes[i].shape(0), 2);
  }
  return SceneGeometry(collision::DrivableArea(std::move(polygons)), std::move(lines),
                       Flags(lane_internal, "lane_internal"), lane_half_width_m);
}

py::dict AreasArrays(const SceneGeometry& geometry, const Array& boxes) {
  RequireShape(boxes, 2, 5, "boxes", "(N, 5)");
  const py::ssize_t n = boxes.shape(0);
  py::array_t<bool> multiple(n), off_road(n), junction(n);
  auto m = multiple.mutable_unchecked<1>();
  auto r = off_road.mutable_unchecked<1>();
  auto j = junction.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const EgoArea a = geometry.Areas(BoxRow(boxes.data() + 5 * i));
    m(i) = a.multiple_lanes;
    r(i) = a.off_road;
    j(i) = a.in_intersection;
  }
  py::dict out;
  out["multiple_lanes"] = multiple;
  out["off_road"] = off_road;
  out["in_intersection"] = junction;
  return out;
}

CollisionScorer MakeScorer(const SceneGeometry& geometry, const Array& object_boxes,
                           const Array& object_speed, const BoolArray& object_static,
                           const CollisionMetricParams& params) {
  RequireShape(object_boxes, 3, 5, "object_boxes", "(O, N, 5)");
  return CollisionScorer(geometry, BoxGrid(object_boxes, "object_boxes"),
                         Matrix(object_speed, "object_speed", "(O, N)"),
                         Flags(object_static, "object_static"), params);
}

py::dict ScoreArrays(const CollisionScorer& scorer, const Array& ego_boxes,
                     const Array& ego_speed) {
  const auto boxes = BoxGrid(ego_boxes, "ego_boxes");
  const Eigen::MatrixXd speed = Matrix(ego_speed, "ego_speed", "(B, N)");
  CollisionScores s;
  {
    py::gil_scoped_release release;
    s = scorer.Score(boxes, speed);
  }
  py::dict out;
  out["nc"] = std::move(s.nc);
  out["first_collision_step"] = std::move(s.first_collision_step);
  out["ttc"] = std::move(s.ttc);
  out["dac"] = std::move(s.dac);
  return out;
}

}  // namespace

PYBIND11_MODULE(_pdm, m) {
  m.doc() = "PDM-score plan tracking: kinematic bicycle + LQR tracker, batched over plans.";

  py::class_<TrackerParams>(m, "TrackerParams")
      .def(py::init<>())
      .def(py::init([](double dt_s, double lat_q_offset, double lat_q_heading, double lat_r_steer,
                       double lon_gain_per_s, double max_steer_rad, double max_accel_mps2,
                       double min_accel_mps2, double wheel_base_m, double accel_time_constant_s,
                       double steering_time_constant_s, int feedforward_preview_steps) {
             TrackerParams p{dt_s,
                             lat_q_offset,
                             lat_q_heading,
                             lat_r_steer,
                             lon_gain_per_s,
                             max_steer_rad,
                             max_accel_mps2,
                             min_accel_mps2,
                             wheel_base_m,
                             accel_time_constant_s,
                             steering_time_constant_s,
                             feedforward_preview_steps};
             ValidateTrackerParams(p);
             return p;
           }),
           py::arg("dt_s"), py::arg("lat_q_offset"), py::arg("lat_q_heading"),
           py::arg("lat_r_steer"), py::arg("lon_gain_per_s"), py::arg("max_steer_rad"),
           py::arg("max_accel_mps2"), py::arg("min_accel_mps2"), py::arg("wheel_base_m"),
           py::arg("accel_time_constant_s") = TrackerParams{}.accel_time_constant_s,
           py::arg("steering_time_constant_s") = TrackerParams{}.steering_time_constant_s,
           py::arg("feedforward_preview_steps") = TrackerParams{}.feedforward_preview_steps)
      .def_readwrite("dt_s", &TrackerParams::dt_s)
      .def_readwrite("lat_q_offset", &TrackerParams::lat_q_offset)
      .def_readwrite("lat_q_heading", &TrackerParams::lat_q_heading)
      .def_readwrite("lat_r_steer", &TrackerParams::lat_r_steer)
      .def_readwrite("lon_gain_per_s", &TrackerParams::lon_gain_per_s)
      .def_readwrite("max_steer_rad", &TrackerParams::max_steer_rad)
      .def_readwrite("max_accel_mps2", &TrackerParams::max_accel_mps2)
      .def_readwrite("min_accel_mps2", &TrackerParams::min_accel_mps2)
      .def_readwrite("wheel_base_m", &TrackerParams::wheel_base_m)
      .def_readwrite("accel_time_constant_s", &TrackerParams::accel_time_constant_s)
      .def_readwrite("steering_time_constant_s", &TrackerParams::steering_time_constant_s)
      .def_readwrite("feedforward_preview_steps", &TrackerParams::feedforward_preview_steps);

  m.attr("kGainTableSize") = kGainTableSize;
  m.attr("kGainSpeedStepMps") = kGainSpeedStepMps;
  m.def("ValidateTrackerParams", &ValidateTrackerParams, py::arg("params"));
  m.def("LqrGainTable", &LqrGainTable, py::arg("params"),
        "(kGainTableSize, 2) LQR gains on (lateral error, heading error), one row per speed.");

  m.def("ProjectPoints", &ProjectPointsArrays, py::arg("points"), py::arg("polyline"),
        "(s, lateral) of the nearest projection of points (N, 2) on polyline (M >= 2, 2).");

  py::class_<IdmParams>(m, "IdmParams")
      .def(py::init([](double min_gap_m, double time_headway_s, double max_accel_mps2,
                       double comfort_decel_mps2, double exponent) {
             IdmParams p{min_gap_m, time_headway_s, max_accel_mps2, comfort_decel_mps2, exponent};
             ValidateIdmParams(p);
             return p;
           }),
           py::arg("min_gap_m"), py::arg("time_headway_s"), py::arg("max_accel_mps2"),
           py::arg("comfort_decel_mps2"), py::arg("exponent"))
      .def_readonly("min_gap_m", &IdmParams::min_gap_m)
      .def_readonly("time_headway_s", &IdmParams::time_headway_s)
      .def_readonly("max_accel_mps2", &IdmParams::max_accel_mps2)
      .def_readonly("comfort_decel_mps2", &IdmParams::comfort_decel_mps2)
      .def_readonly("exponent", &IdmParams::exponent);
  m.def("IdmAccel", &IdmAccel, py::arg("v"), py::arg("v0"), py::arg("gap"), py::arg("dv"),
        py::arg("params"));
  m.def("IdmRollout", &IdmRolloutArrays, py::arg("speed_mps"), py::arg("desired_speed_mps"),
        py::arg("lateral_offsets_m"), py::arg("rear_s"), py::arg("front_s"), py::arg("speed"),
        py::arg("lateral_m"), py::arg("half_width_m"), py::arg("stop_s"), py::arg("front_m"),
        py::arg("dt_s"), py::arg("num_steps"), py::arg("params"),
        "(P, num_steps + 1) IDM arc lengths of the proposals; objects are (O, num_steps + 1).");

  py::enum_<CollisionKind>(m, "CollisionKind")
      .value("kStoppedEgo", kStoppedEgo)
      .value("kStoppedTrack", kStoppedTrack)
      .value("kActiveFront", kActiveFront)
      .value("kActiveRear", kActiveRear)
      .value("kActiveLateral", kActiveLateral);
  py::class_<CollisionMetricParams>(m, "CollisionMetricParams")
      .def(py::init([](double stopped_speed_mps, double ttc_min_speed_mps, double ahead_angle_rad,
                       double behind_angle_rad, double static_collision_score,
                       double lane_half_width_m, std::vector<double> ttc_horizons_s,
                       std::vector<int> ttc_horizon_steps, double rear_axle_to_center_m,
                       bool ignore_initial_overlaps) {
             CollisionMetricParams p{stopped_speed_mps,         ttc_min_speed_mps,
                                     ahead_angle_rad,           behind_angle_rad,
                                     static_collision_score,    lane_half_width_m,
                                     std::move(ttc_horizons_s), std::move(ttc_horizon_steps),
                                     rear_axle_to_center_m,     ignore_initial_overlaps};
             ValidateCollisionMetricParams(p);
             return p;
           }),
           py::arg("stopped_speed_mps"), py::arg("ttc_min_speed_mps"), py::arg("ahead_angle_rad"),
           py::arg("behind_angle_rad"), py::arg("static_collision_score"),
           py::arg("lane_half_width_m"), py::arg("ttc_horizons_s"), py::arg("ttc_horizon_steps"),
           py::arg("rear_axle_to_center_m"), py::arg("ignore_initial_overlaps"))
      .def_readonly("stopped_speed_mps", &CollisionMetricParams::stopped_speed_mps)
      .def_readonly("ttc_min_speed_mps", &CollisionMetricParams::ttc_min_speed_mps)
      .def_readonly("ahead_angle_rad", &CollisionMetricParams::ahead_angle_rad)
      .def_readonly("behind_angle_rad", &CollisionMetricParams::behind_angle_rad)
      .def_readonly("static_collision_score", &CollisionMetricParams::static_collision_score)
      .def_readonly("lane_half_width_m", &CollisionMetricParams::lane_half_width_m)
      .def_readonly("ttc_horizons_s", &CollisionMetricParams::ttc_horizons_s)
      .def_readonly("ttc_horizon_steps", &CollisionMetricParams::ttc_horizon_steps)
      .def_readonly("rear_axle_to_center_m", &CollisionMetricParams::rear_axle_to_center_m)
      .def_readonly("ignore_initial_overlaps", &CollisionMetricParams::ignore_initial_overlaps);
  py::class_<SceneGeometry>(m, "SceneGeometry")
      .def(py::init(&MakeGeometry), py::arg("drivable_area"), py::arg("lanes"),
           py::arg("lane_internal"), py::arg("lane_half_width_m"),
           "drivable_area: polygons (Q, 2); lanes: centerlines (n >= 1, 2); lane_internal (L,).")
      .def("Areas", &AreasArrays, py::arg("boxes"),
           "boxes (N, 5) -> dict of bool (N,): multiple_lanes, off_road, in_intersection.")
      .def(
          "InIntersection",
          [](const SceneGeometry& geometry, const Array& points) {
            RequireShape(points, 2, 2, "points", "(N, 2)");
            const py::ssize_t n = points.shape(0);
            py::array_t<bool> out(n);
            auto o = out.mutable_unchecked<1>();
            for (py::ssize_t i = 0; i < n; ++i) {
              o(i) = geometry.InIntersection(points.data()[2 * i], points.data()[2 * i + 1]);
            }
            return out;
          },
          py::arg("points"), "points (N, 2) -> bool (N,): the lane nearest each is internal.");
  m.def(
      "ClassifyCollision",
      [](const Array& ego, double ego_speed_mps, const Array& object, double object_speed_mps,
         const CollisionMetricParams& params) {
        const auto e = OneBox(ego, "ego");
        const auto o = OneBox(object, "object");
        collision::ValidateBox(e, "ego");
        collision::ValidateBox(o, "object");
        return ClassifyCollision(e, ego_speed_mps, o, object_speed_mps, params);
      },
      py::arg("ego"), py::arg("ego_speed_mps"), py::arg("object"), py::arg("object_speed_mps"),
      py::arg("params"),
      "nuPlan's collision type of one contact; boxes (5,); the ego's rear axle is "
      "params.rear_axle_to_center_m behind its box centre.");
  m.def("IsAtFault", &IsAtFault, py::arg("kind"), py::arg("ego_in_multiple_lanes_or_off_road"));
  py::class_<CollisionScorer>(m, "CollisionScorer")
      .def(py::init(&MakeScorer), py::arg("geometry"), py::arg("object_boxes"),
           py::arg("object_speed"), py::arg("object_static"), py::arg("params"),
           "object_boxes (O, N, 5) world (NaN pose = absent), object_speed (O, N), "
           "object_static (O,).")
      .def_property_readonly("geometry", &CollisionScorer::geometry)
      .def("Score", &ScoreArrays, py::arg("ego_boxes"), py::arg("ego_speed"),
           "ego_boxes (B, N, 5), ego_speed (B, N) -> dict nc, first_collision_step, ttc, dac "
           "(B,).");

  py::class_<Tracker>(m, "Tracker")
      .def(py::init<const TrackerParams&>(), py::arg("params"))
      .def_property_readonly("params", &Tracker::params)
      .def_property_readonly("gains", &Tracker::gains)
      .def("Simulate", &SimulateArrays, py::arg("x"), py::arg("y"), py::arg("yaw"),
           py::arg("speed"), py::arg("accel"), py::arg("curvature"), py::arg("speed_mps"),
           py::arg("accel_mps2") = py::none(), py::arg("steer_rad") = py::none(),
           "Track each reference row (B, N) from the origin at speed_mps (B,), the actuators "
           "starting at accel_mps2 (B,) and steer_rad (B,) (None: zeros); returns a dict of "
           "(B, N) arrays x, y, yaw, speed, accel, steer (applied, after the actuator lag).");
}

}  // namespace sng::pdm
