// pybind11 binding of sng_core as sng._sng_core (re-exported by python/sng/core.py). Names and
// argument names follow the C++ API; poses and points go in and out as numpy arrays.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sng/check.h"
#include "sng/sng.h"

namespace py = pybind11;

namespace sng {
namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string ShapeString(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A float64 array with `ndim` dimensions and, where cols >= 0, that many columns.
DoubleArray AsArray(const py::handle& obj, int ndim, py::ssize_t cols, const std::string& field,
                    const std::string& expected) {
  DoubleArray a;
  try {
    a = DoubleArray::ensure(obj);
  } catch (const py::error_already_set&) {
    a = DoubleArray();
  }
  if (!a) throw std::invalid_argument(field + ": expected a float array " + expected);
  if (a.ndim() != ndim || (cols >= 0 && a.shape(ndim - 1) != cols)) {
    throw std::invalid_argument(field + ": expected shape " + expected + ", got " + ShapeString(a));
  }
  return a;
}

Pose2 ToPose(const py::handle& obj, const std::string& field) {
  if (py::isinstance<Pose2>(obj)) return obj.cast<Pose2>();
  const DoubleArray a = AsArray(obj, 1, 3, field, "(3,) [x, y, yaw]");
  return Pose2{a.at(0), a.at(1), a.at(2)};
}

std::vector<Eigen::Vector2d> ToPoints(const py::handle& obj, const std::string& field) {
  const DoubleArray a = AsArray(obj, 2, 2, field, "(P, 2)");
  std::vector<Eigen::Vector2d> points(a.shape(0));
  const double* d = a.data();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) points[i] = Eigen::Vector2d(d[2 * i], d[2 * i + 1]);
  return points;
}

int ToInt(double v, const std::string& field) {
  if (!std::isfinite(v) || v != static_cast<double>(static_cast<long long>(v))) {
    throw std::invalid_argument(field + ": " + FormatDouble(v) + " is not an integer");
  }
  return static_cast<int>(v);
}

std::vector<Maneuver> ToManeuvers(const py::handle& obj) {
  std::vector<Maneuver> out;
  if (obj.is_none()) return out;
  if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
    bool all_maneuvers = true;
    for (const py::handle item : seq) {
      all_maneuvers = all_maneuvers && py::isinstance<Maneuver>(item);
    }
    if (all_maneuvers) {
      for (const py::handle item : seq) out.push_back(item.cast<Maneuver>());
      return out;
    }
    if (py::len(seq) == 0) return out;
  }
  const DoubleArray a = AsArray(obj, 2, 4, "maneuvers", "(K, 4) [s, action, hint, exit_number]");
  const double* d = a.data();
  for (py::ssize_t k = 0; k < a.shape(0); ++k) {
    const std::string f = "maneuvers[" + std::to_string(k) + "]";
    Maneuver m;
    m.s = d[4 * k];
    m.action = ActionFromInt(ToInt(d[4 * k + 1], f + ".action"), f + ".action");
    m.hint = HintFromInt(ToInt(d[4 * k + 2], f + ".hint"), f + ".hint");
    m.exit_number = ToInt(d[4 * k + 3], f + ".exit_number");
    out.push_back(m);
  }
  return out;
}

py::array_t<double> PointsToArray(const std::vector<Eigen::Vector2d>& points) {
  py::array_t<double> a({static_cast<py::ssize_t>(points.size()), py::ssize_t{2}});
  double* d = a.mutable_data();
  for (std::size_t i = 0; i < points.size(); ++i) {
    d[2 * i] = points[i].x();
    d[2 * i + 1] = points[i].y();
  }
  return a;
}

py::array_t<double> VectorToArray(const Eigen::Vector2d& v) {
  py::array_t<double> a(2);
  a.mutable_at(0) = v.x();
  a.mutable_at(1) = v.y();
  return a;
}

py::array_t<uint8_t> MaskToArray(const std::vector<uint8_t>& mask) {
  py::array_t<uint8_t> a(static_cast<py::ssize_t>(mask.size()));
  if (!mask.empty()) std::memcpy(a.mutable_data(), mask.data(), mask.size());
  return a;
}

// Sets fields of `self` from keyword arguments (SngParams(num_points=8, spacing_m=5.0)).
void SetFromKwargs(py::object self, const py::kwargs& kwargs, const char* type) {
  for (const auto& item : kwargs) {
    const std::string key = py::str(item.first);
    if (!py::hasattr(self, key.c_str())) {
      throw std::invalid_argument(std::string(type) + ": unknown field '" + key + "'");
    }
    py::setattr(self, key.c_str(), item.second);
  }
}

std::optional<double> ToHint(const py::handle& obj) {
  if (obj.is_none()) return std::nullopt;
  return obj.cast<double>();
}

py::dict ComputeSngBatch(const Route& route, const py::object& poses, const py::object& speeds,
                         const SngParams& params, const py::object& s_hints, uint64_t noise_seed) {
  const DoubleArray p = AsArray(poses, 2, 3, "poses", "(N, 3) [x, y, yaw]");
  const py::ssize_t n = p.shape(0);
  const DoubleArray v = AsArray(speeds, 1, -1, "speeds", "(N,)");
  if (v.shape(0) != n) {
    throw std::invalid_argument("speeds: expected shape (" + std::to_string(n) + ",), got " +
                                ShapeString(v));
  }
  DoubleArray h;
  const bool hinted = !s_hints.is_none();
  if (hinted) {
    h = AsArray(s_hints, 1, -1, "s_hints", "(N,)");
    if (h.shape(0) != n) {
      throw std::invalid_argument("s_hints: expected shape (" + std::to_string(n) + ",), got " +
                                  ShapeString(h));
    }
  }
  params.Validate();
  const py::ssize_t np = params.num_points;
  py::array_t<double> path({n, np, py::ssize_t{2}});
  py::array_t<uint8_t> mask({n, np});
  py::array_t<double> s(n), lateral(n), heading(n), distance(n), time(n);
  py::array_t<bool> off_route(n);
  py::array_t<int8_t> current(n), next(n), hint(n), next_hint(n), command(n);
  py::array_t<int32_t> exit_number(n), next_exit_number(n);
  std::vector<std::string> texts(n);
  {
    const double* pd = p.data();
    const double* vd = v.data();
    const double* hd = hinted ? h.data() : nullptr;
    double* path_d = path.mutable_data();
    uint8_t* mask_d = mask.mutable_data();
    double* s_d = s.mutable_data();
    double* lat_d = lateral.mutable_data();
    double* head_d = heading.mutable_data();
    double* dist_d = distance.mutable_data();
    double* time_d = time.mutable_data();
    bool* off_d = off_route.mutable_data();
    int8_t* cur_d = current.mutable_data();
    int8_t* next_d = next.mutable_data();
    int8_t* hint_d = hint.mutable_data();
    int8_t* next_hint_d = next_hint.mutable_data();
    int32_t* next_exit_d = next_exit_number.mutable_data();
    int8_t* cmd_d = command.mutable_data();
    int32_t* exit_d = exit_number.mutable_data();
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      Sng out;
      try {
        const Pose2 ego{pd[3 * i], pd[3 * i + 1], pd[3 * i + 2]};
        const std::optional<double> hint_i = hinted ? std::optional<double>(hd[i]) : std::nullopt;
        out = ComputeSng(route, ego, vd[i], hint_i, params, noise_seed + static_cast<uint64_t>(i));
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("ComputeSngBatch row " + std::to_string(i) + ": " + e.what());
      }
      for (py::ssize_t j = 0; j < np; ++j) {
        path_d[(i * np + j) * 2] = out.path.points[j].x();
        path_d[(i * np + j) * 2 + 1] = out.path.points[j].y();
        mask_d[i * np + j] = out.path.mask[j];
      }
      s_d[i] = out.localization.s;
      lat_d[i] = out.localization.lateral_offset;
      head_d[i] = out.localization.heading_error;
      off_d[i] = out.localization.off_route;
      cur_d[i] = static_cast<int8_t>(out.tbt.current_action);
      dist_d[i] = out.tbt.distance_m;
      time_d[i] = out.tbt.time_s;
      next_d[i] = static_cast<int8_t>(out.tbt.next_action);
      hint_d[i] = static_cast<int8_t>(out.tbt.hint);
      exit_d[i] = out.tbt.exit_number;
      next_hint_d[i] = static_cast<int8_t>(out.tbt.next_hint);
      next_exit_d[i] = out.tbt.next_exit_number;
      cmd_d[i] = static_cast<int8_t>(out.command);
      texts[i] = std::move(out.text);
    }
  }
  py::dict d;
  d["path"] = path;
  d["mask"] = mask;
  d["s"] = s;
  d["lateral_offset"] = lateral;
  d["heading_error"] = heading;
  d["off_route"] = off_route;
  d["current_action"] = current;
  d["distance_m"] = distance;
  d["time_s"] = time;
  d["next_action"] = next;
  d["hint"] = hint;
  d["exit_number"] = exit_number;
  d["next_hint"] = next_hint;
  d["next_exit_number"] = next_exit_number;
  d["command"] = command;
  d["text"] = py::cast(texts);
  return d;
}

}  // namespace
}  // namespace sng

PYBIND11_MODULE(_sng_core, m) {
  using namespace sng;
  m.doc() = "SNG core (C++): route, localisation, navigation path, noise, TBT, driving command.";

  py::enum_<Action>(m, "Action", py::arithmetic(), "maneuver_t.ACTION_* values")
      .value("kUnknown", Action::kUnknown)
      .value("kNone", Action::kNone)
      .value("kStraight", Action::kStraight)
      .value("kTurnLeft", Action::kTurnLeft)
      .value("kTurnRight", Action::kTurnRight)
      .value("kUTurn", Action::kUTurn)
      .value("kKeepLeft", Action::kKeepLeft)
      .value("kKeepRight", Action::kKeepRight)
      .value("kEnterRoundabout", Action::kEnterRoundabout);
  py::enum_<Hint>(m, "Hint", py::arithmetic(), "maneuver_t.HINT_* values")
      .value("kUnknown", Hint::kUnknown)
      .value("kNone", Hint::kNone)
      .value("kEnterHighway", Hint::kEnterHighway)
      .value("kExitHighway", Hint::kExitHighway)
      .value("kEnterTunnel", Hint::kEnterTunnel)
      .value("kEnterLeftTurnLane", Hint::kEnterLeftTurnLane)
      .value("kEnterRightTurnLane", Hint::kEnterRightTurnLane)
      .value("kTakeRoundaboutExit", Hint::kTakeRoundaboutExit)
      .value("kMerge", Hint::kMerge)
      .value("kEnterRamp", Hint::kEnterRamp);
  py::enum_<Command>(m, "Command", py::arithmetic(), "sng_t.COMMAND_* values")
      .value("kLeft", Command::kLeft)
      .value("kForward", Command::kForward)
      .value("kRight", Command::kRight)
      .value("kUnknown", Command::kUnknown);

  m.attr("kMaxRoundaboutExit") = kMaxRoundaboutExit;
  m.attr("kTbtNowS") = kTbtNowS;
  m.attr("kMaxPathPoints") = kMaxPathPoints;
  m.attr("kCommandLookaheadM") = kCommandLookaheadM;
  m.attr("kCommandLateralM") = kCommandLateralM;
  m.attr("kCommandEndToleranceM") = kCommandEndToleranceM;

  py::class_<Maneuver>(m, "Maneuver", "One maneuver at arc length s [m] along a route.")
      .def(py::init([](double s, int action, int hint, int exit_number) {
             return Maneuver{s, ActionFromInt(action, "action"), HintFromInt(hint, "hint"),
                             exit_number};
           }),
           py::arg("s"), py::arg("action"), py::arg("hint") = static_cast<int>(Hint::kNone),
           py::arg("exit_number") = 0)
      .def_readwrite("s", &Maneuver::s)
      .def_readwrite("action", &Maneuver::action)
      .def_readwrite("hint", &Maneuver::hint)
      .def_readwrite("exit_number", &Maneuver::exit_number)
      .def("__repr__", [](const Maneuver& x) {
        return "Maneuver(s=" + FormatDouble(x.s) + ", action=" + ActionName(x.action) +
               ", hint=" + HintName(x.hint) + ", exit_number=" + std::to_string(x.exit_number) +
               ")";
      });

  py::class_<Pose2>(m, "Pose2", "World pose: x, y [m], yaw [rad] counter-clockwise from +x.")
      .def(py::init<>())
      .def(py::init([](double x, double y, double yaw) {
             return Pose2{x, y, yaw};
           }),
           py::arg("x"), py::arg("y"), py::arg("yaw"))
      .def_readwrite("x", &Pose2::x)
      .def_readwrite("y", &Pose2::y)
      .def_readwrite("yaw", &Pose2::yaw)
      .def("__repr__", [](const Pose2& p) {
        return "Pose2(x=" + FormatDouble(p.x) + ", y=" + FormatDouble(p.y) +
               ", yaw=" + FormatDouble(p.yaw) + ")";
      });

  py::class_<Route>(m, "Route",
                    "Route(points (P,2), maneuvers): list of Maneuver or (K,4) array "
                    "[s, action, hint, exit_number]; raises ValueError naming the bad field.")
      .def(py::init([](const py::object& points, const py::object& maneuvers) {
             return Route(ToPoints(points, "points"), ToManeuvers(maneuvers));
           }),
           py::arg("points"), py::arg("maneuvers") = py::none())
      .def_property_readonly("points", [](const Route& r) { return PointsToArray(r.points()); })
      .def_property_readonly("cumulative_s",
                             [](const Route& r) { return py::array(py::cast(r.cumulative_s())); })
      .def_property_readonly("maneuvers", &Route::maneuvers)
      .def_property_readonly(
          "maneuvers_array",
          [](const Route& r) {
            const auto& ms = r.maneuvers();
            py::array_t<double> a({static_cast<py::ssize_t>(ms.size()), py::ssize_t{4}});
            double* d = a.mutable_data();
            for (std::size_t k = 0; k < ms.size(); ++k) {
              d[4 * k] = ms[k].s;
              d[4 * k + 1] = static_cast<int>(ms[k].action);
              d[4 * k + 2] = static_cast<int>(ms[k].hint);
              d[4 * k + 3] = ms[k].exit_number;
            }
            return a;
          })
      .def_property_readonly("length", &Route::length)
      .def_property_readonly("num_segments", &Route::num_segments)
      .def("SegmentAt", &Route::SegmentAt, py::arg("s"))
      .def(
          "PointAt", [](const Route& r, double s) { return VectorToArray(r.PointAt(s)); },
          py::arg("s"), "World point (2,) at arc length s (clamped to [0, length]).")
      .def(
          "PointsAt",
          [](const Route& r, const py::object& s) {
            const DoubleArray a = AsArray(s, 1, -1, "s", "(N,)");
            std::vector<Eigen::Vector2d> pts(a.shape(0));
            for (py::ssize_t i = 0; i < a.shape(0); ++i) pts[i] = r.PointAt(a.at(i));
            return PointsToArray(pts);
          },
          py::arg("s"), "World points (N, 2) at arc lengths s (N,).")
      .def(
          "TangentAt", [](const Route& r, double s) { return VectorToArray(r.TangentAt(s)); },
          py::arg("s"))
      .def("YawAt", &Route::YawAt, py::arg("s"))
      .def("FirstManeuverAtOrAfter", &Route::FirstManeuverAtOrAfter, py::arg("s"))
      .def("__repr__", [](const Route& r) {
        return "Route(points=" + std::to_string(r.points().size()) +
               ", length=" + FormatDouble(r.length()) +
               " m, maneuvers=" + std::to_string(r.maneuvers().size()) + ")";
      });

  py::class_<PathNoise>(m, "PathNoise", "Training noise on the navigation path (off by default).")
      .def(py::init([](const py::kwargs& kwargs) {
        py::object self = py::cast(PathNoise{});
        SetFromKwargs(self, kwargs, "PathNoise");
        return self.cast<PathNoise>();
      }))
      .def_readwrite("enabled", &PathNoise::enabled)
      .def_readwrite("longitudinal_sigma_m", &PathNoise::longitudinal_sigma_m)
      .def_readwrite("lateral_sigma_m", &PathNoise::lateral_sigma_m)
      .def_readwrite("heading_sigma_rad", &PathNoise::heading_sigma_rad)
      .def_readwrite("jitter_sigma_m", &PathNoise::jitter_sigma_m)
      .def_readwrite("clip_sigmas", &PathNoise::clip_sigmas);

  py::class_<SngParams>(m, "SngParams", "Every SNG tunable, with units (see sng_params.h).")
      .def(py::init([](const py::kwargs& kwargs) {
        py::object self = py::cast(SngParams{});
        SetFromKwargs(self, kwargs, "SngParams");
        return self.cast<SngParams>();
      }))
      .def_readwrite("num_points", &SngParams::num_points)
      .def_readwrite("spacing_m", &SngParams::spacing_m)
      .def_readwrite("off_route_threshold_m", &SngParams::off_route_threshold_m)
      .def_readwrite("speed_floor_mps", &SngParams::speed_floor_mps)
      .def_readwrite("search_back_m", &SngParams::search_back_m)
      .def_readwrite("search_ahead_m", &SngParams::search_ahead_m)
      .def_readwrite("heading_weight_m_per_rad", &SngParams::heading_weight_m_per_rad)
      .def_readwrite("noise", &SngParams::noise)
      .def("Validate", &SngParams::Validate);

  py::class_<Localization>(m, "Localization")
      .def(py::init<>())
      .def_readwrite("s", &Localization::s)
      .def_readwrite("lateral_offset", &Localization::lateral_offset)
      .def_readwrite("heading_error", &Localization::heading_error)
      .def_readwrite("off_route", &Localization::off_route)
      .def("__repr__", [](const Localization& l) {
        return "Localization(s=" + FormatDouble(l.s) +
               ", lateral_offset=" + FormatDouble(l.lateral_offset) +
               ", heading_error=" + FormatDouble(l.heading_error) +
               ", off_route=" + (l.off_route ? "True" : "False") + ")";
      });

  py::class_<NavigationPath>(m, "NavigationPath",
                             "points (N,2) ego frame [m], mask (N,) uint8, spacing_m [m].")
      .def(py::init<>())
      .def_property_readonly("points",
                             [](const NavigationPath& p) { return PointsToArray(p.points); })
      .def_property_readonly("mask", [](const NavigationPath& p) { return MaskToArray(p.mask); })
      .def_readwrite("spacing_m", &NavigationPath::spacing_m);

  py::class_<Tbt>(m, "Tbt", "Turn-by-turn fields (see tbt.h).")
      .def(py::init([](const py::kwargs& kwargs) {
        py::object self = py::cast(Tbt{});
        SetFromKwargs(self, kwargs, "Tbt");
        return self.cast<Tbt>();
      }))
      .def_readwrite("current_action", &Tbt::current_action)
      .def_readwrite("distance_m", &Tbt::distance_m)
      .def_readwrite("time_s", &Tbt::time_s)
      .def_readwrite("next_action", &Tbt::next_action)
      .def_readwrite("hint", &Tbt::hint)
      .def_readwrite("exit_number", &Tbt::exit_number)
      .def_readwrite("next_hint", &Tbt::next_hint)
      .def_readwrite("next_exit_number", &Tbt::next_exit_number)
      .def("__repr__", [](const Tbt& t) {
        return "Tbt(current_action=" + ActionName(t.current_action) +
               ", distance_m=" + FormatDouble(t.distance_m) + ", time_s=" + FormatDouble(t.time_s) +
               ", next_action=" + ActionName(t.next_action) + ", hint=" + HintName(t.hint) +
               ", exit_number=" + std::to_string(t.exit_number) +
               ", next_hint=" + HintName(t.next_hint) +
               ", next_exit_number=" + std::to_string(t.next_exit_number) + ")";
      });

  py::class_<Sng>(m, "Sng")
      .def(py::init<>())
      .def_readwrite("localization", &Sng::localization)
      .def_readwrite("path", &Sng::path)
      .def_readwrite("tbt", &Sng::tbt)
      .def_readwrite("text", &Sng::text)
      .def_readwrite("command", &Sng::command);

  m.def("ActionName", &ActionName, py::arg("action"));
  m.def("HintName", &HintName, py::arg("hint"));
  m.def("CommandName", &CommandName, py::arg("command"));
  m.def("ActionPhrase", &ActionPhrase, py::arg("action"));
  m.def("HintPhrase", &HintPhrase, py::arg("hint"), py::arg("exit_number") = 0);
  m.def("IsRoundaboutExit", &IsRoundaboutExit, py::arg("maneuver"));
  m.def("Ordinal", &Ordinal, py::arg("n"));
  m.def("WrapAngle", &WrapAngle, py::arg("angle"));

  m.def(
      "Localize",
      [](const Route& route, const py::object& ego, const py::object& s_hint,
         const SngParams& params) {
        return Localize(route, ToPose(ego, "ego"), ToHint(s_hint), params);
      },
      py::arg("route"), py::arg("ego"), py::arg("s_hint") = py::none(),
      py::arg("params") = SngParams{},
      "Project ego (Pose2 or (3,) array) onto the route; s_hint = previous s or None.");
  m.def(
      "LocalizeExhaustive",
      [](const Route& route, const py::object& ego, const SngParams& params) {
        return LocalizeExhaustive(route, ToPose(ego, "ego"), params);
      },
      py::arg("route"), py::arg("ego"), py::arg("params") = SngParams{},
      "The global best by visiting every segment (reference of Localize without a hint).");
  m.def(
      "ComputeNavigationPath",
      [](const Route& route, const py::object& ego, double s, int num_points, double spacing_m) {
        return ComputeNavigationPath(route, ToPose(ego, "ego"), s, num_points, spacing_m);
      },
      py::arg("route"), py::arg("ego"), py::arg("s"), py::arg("num_points") = 4,
      py::arg("spacing_m") = 10.0,
      "Route points at s + i*spacing_m (i = 1..num_points) in the ego frame; padding mask 0.");
  m.def(
      "ComputeNoisyNavigationPath",
      [](const Route& route, const py::object& ego, double s, int num_points, double spacing_m,
         const PathNoise& noise, uint64_t noise_seed) {
        return ComputeNoisyNavigationPath(route, ToPose(ego, "ego"), s, num_points, spacing_m,
                                          noise, noise_seed);
      },
      py::arg("route"), py::arg("ego"), py::arg("s"), py::arg("num_points") = 4,
      py::arg("spacing_m") = 10.0, py::arg("noise") = PathNoise{}, py::arg("noise_seed") = 0);
  m.def("ComputeTbt", &ComputeTbt, py::arg("route"), py::arg("s"), py::arg("speed_mps"),
        py::arg("params") = SngParams{});
  m.def("TbtText", &TbtText, py::arg("tbt"));
  m.def("TbtTokens", &TbtTokens, py::arg("text"));
  m.def("TbtVocabulary", &TbtVocabulary);
  m.def("RoundTbtNumber", &RoundTbtNumber, py::arg("x"));
  m.def(
      "DrivingCommand",
      [](const py::object& route, const py::object& ego, double s) {
        if (route.is_none()) return Command::kUnknown;
        return DrivingCommand(route.cast<const Route&>(), ToPose(ego, "ego"), s);
      },
      py::arg("route"), py::arg("ego"), py::arg("s"),
      "NAVSIM command from the route point 20 m ahead; route None -> Command.kUnknown.");
  m.def(
      "ComputeSng",
      [](const Route& route, const py::object& ego, double speed_mps, const py::object& s_hint,
         const SngParams& params, uint64_t noise_seed) {
        return ComputeSng(route, ToPose(ego, "ego"), speed_mps, ToHint(s_hint), params, noise_seed);
      },
      py::arg("route"), py::arg("ego"), py::arg("speed_mps"), py::arg("s_hint") = py::none(),
      py::arg("params") = SngParams{}, py::arg("noise_seed") = 0);
  m.def("ComputeSngBatch", &ComputeSngBatch, py::arg("route"), py::arg("poses"), py::arg("speeds"),
        py::arg("params") = SngParams{}, py::arg("s_hints") = py::none(), py::arg("noise_seed") = 0,
        "ComputeSng for each row of poses (N,3) with speeds (N,) [and s_hints (N,)]; row i uses "
        "noise_seed + i. Returns a dict of numpy arrays plus 'text' (list of str).");
}
