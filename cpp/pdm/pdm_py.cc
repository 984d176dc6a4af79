// Python bindings of sng_pdm: module sng._pdm (used by sng.eval.simulation). Names and argument
// names follow the C++; arrays are numpy (B, N) float64, the GIL is released while simulating.
#include <stdexcept>
#include <string>
#include <utility>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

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
                        const Eigen::VectorXd& speed_mps) {
  const Reference ref{Matrix2d(x, "x"),         Matrix2d(y, "y"),
                      Matrix2d(yaw, "yaw"),     Matrix2d(speed, "speed"),
                      Matrix2d(accel, "accel"), Matrix2d(curvature, "curvature")};
  States s;
  {
    py::gil_scoped_release release;
    s = tracker.Simulate(ref, speed_mps);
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
  return IdmRollout(speed_mps, desired_speed_mps, lateral_offsets_m, objects, stop_s, front_m,
                    dt_s, num_steps, params);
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

}  // namespace

PYBIND11_MODULE(_pdm, m) {
  m.doc() = "PDM-score plan tracking: kinematic bicycle + LQR tracker, batched over plans.";

  py::class_<TrackerParams>(m, "TrackerParams")
      .def(py::init<>())
      .def(py::init([](double dt_s, double lat_q_offset, double lat_q_heading,
                       double lat_r_steer, double lon_gain_per_s, double max_steer_rad,
                       double max_accel_mps2, double min_accel_mps2, double wheel_base_m) {
             TrackerParams p{dt_s,          lat_q_offset,   lat_q_heading,
                             lat_r_steer,   lon_gain_per_s, max_steer_rad,
                             max_accel_mps2, min_accel_mps2, wheel_base_m};
             ValidateTrackerParams(p);
             return p;
           }),
           py::arg("dt_s"), py::arg("lat_q_offset"), py::arg("lat_q_heading"),
           py::arg("lat_r_steer"), py::arg("lon_gain_per_s"), py::arg("max_steer_rad"),
           py::arg("max_accel_mps2"), py::arg("min_accel_mps2"), py::arg("wheel_base_m"))
      .def_readwrite("dt_s", &TrackerParams::dt_s)
      .def_readwrite("lat_q_offset", &TrackerParams::lat_q_offset)
      .def_readwrite("lat_q_heading", &TrackerParams::lat_q_heading)
      .def_readwrite("lat_r_steer", &TrackerParams::lat_r_steer)
      .def_readwrite("lon_gain_per_s", &TrackerParams::lon_gain_per_s)
      .def_readwrite("max_steer_rad", &TrackerParams::max_steer_rad)
      .def_readwrite("max_accel_mps2", &TrackerParams::max_accel_mps2)
      .def_readwrite("min_accel_mps2", &TrackerParams::min_accel_mps2)
      .def_readwrite("wheel_base_m", &TrackerParams::wheel_base_m);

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
             IdmParams p{min_gap_m, time_headway_s, max_accel_mps2, comfort_decel_mps2,
                         exponent};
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

  py::class_<Tracker>(m, "Tracker")
      .def(py::init<const TrackerParams&>(), py::arg("params"))
      .def_property_readonly("params", &Tracker::params)
      .def_property_readonly("gains", &Tracker::gains)
      .def("Simulate", &SimulateArrays, py::arg("x"), py::arg("y"), py::arg("yaw"),
           py::arg("speed"), py::arg("accel"), py::arg("curvature"), py::arg("speed_mps"),
           "Track each reference row (B, N) from the origin at speed_mps (B,); returns a dict "
           "of (B, N) arrays x, y, yaw, speed, accel, steer.");
}

}  // namespace sng::pdm
