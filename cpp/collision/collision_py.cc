// Python bindings of sng_collision: module sng._collision (re-exported by sng.collision).
// Names and argument names follow the C++; the *_per_step and boxes arguments also accept numpy
// arrays with columns (x, y, yaw, length, width).
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "collision/collision.h"
#include "collision/drivable_area.h"

namespace py = pybind11;

namespace sng::collision {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string ShapeOf(const Array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

void CheckShape(const Array& a, py::ssize_t ndim, const char* name, const char* expected) {
  if (a.ndim() != ndim || a.shape(ndim - 1) != 5) {
    throw std::invalid_argument(std::string(name) + " must have shape " + expected + ", got " +
                                ShapeOf(a));
  }
}

Box2 Row(const double* p) { return Box2{p[0], p[1], p[2], p[3], p[4]}; }

std::vector<Box2> BoxesFromArray(const Array& a, const char* name) {
  CheckShape(a, 2, name, "(N, 5)");
  std::vector<Box2> out(static_cast<size_t>(a.shape(0)));
  const double* p = a.data();
  for (size_t i = 0; i < out.size(); ++i) out[i] = Row(p + 5 * i);
  return out;
}

std::vector<std::vector<Box2>> ObjectsFromArray(const Array& a, const char* name) {
  CheckShape(a, 3, name, "(O, T, 5)");
  const size_t num_objects = static_cast<size_t>(a.shape(0));
  const size_t num_steps = static_cast<size_t>(a.shape(1));
  std::vector<std::vector<Box2>> out(num_objects, std::vector<Box2>(num_steps));
  const double* p = a.data();
  for (size_t o = 0; o < num_objects; ++o) {
    for (size_t t = 0; t < num_steps; ++t) out[o][t] = Row(p + 5 * (o * num_steps + t));
  }
  return out;
}

py::array_t<bool> MatrixToArray(const std::vector<std::vector<bool>>& m, size_t num_objects) {
  py::array_t<bool> out(
      {static_cast<py::ssize_t>(m.size()), static_cast<py::ssize_t>(num_objects)});
  auto r = out.mutable_unchecked<2>();
  for (size_t t = 0; t < m.size(); ++t) {
    for (size_t o = 0; o < num_objects; ++o) r(t, o) = m[t][o];
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_collision, m) {
  m.doc() = "Oriented-box collisions over time and drivable-area tests (FCL narrow phase).";

  py::class_<Box2>(m, "Box2")
      .def(py::init([](double x, double y, double yaw, double length, double width) {
             return Box2{x, y, yaw, length, width};
           }),
           py::arg("x"), py::arg("y"), py::arg("yaw"), py::arg("length"), py::arg("width"))
      .def_readwrite("x", &Box2::x)
      .def_readwrite("y", &Box2::y)
      .def_readwrite("yaw", &Box2::yaw)
      .def_readwrite("length", &Box2::length)
      .def_readwrite("width", &Box2::width)
      .def("__repr__", [](const Box2& b) {
        std::ostringstream s;
        s << "Box2(x=" << b.x << ", y=" << b.y << ", yaw=" << b.yaw << ", length=" << b.length
          << ", width=" << b.width << ")";
        return s.str();
      });

  py::class_<CollisionHit>(m, "CollisionHit")
      .def(py::init([](int step, int object) {
             return CollisionHit{step, object};
           }),
           py::arg("step"), py::arg("object"))
      .def_readwrite("step", &CollisionHit::step)
      .def_readwrite("object", &CollisionHit::object)
      .def("__eq__", [](const CollisionHit& a,
                        const CollisionHit& b) { return a.step == b.step && a.object == b.object; })
      .def("__repr__", [](const CollisionHit& h) {
        return "CollisionHit(step=" + std::to_string(h.step) +
               ", object=" + std::to_string(h.object) + ")";
      });

  m.def("BoxesOverlap", &BoxesOverlap, py::arg("a"), py::arg("b"));
  m.def(
      "BoxCorners",
      [](const Box2& box) {
        ValidateBox(box, "box");
        Eigen::Matrix<double, 4, 2, Eigen::RowMajor> out;
        const auto c = BoxCorners(box);
        for (int i = 0; i < 4; ++i) out.row(i) = c[static_cast<size_t>(i)].transpose();
        return out;
      },
      py::arg("box"), "Corners (4, 2) in order FL, RL, RR, FR.");
  m.def(
      "BoxCorners",
      [](const Array& boxes) {
        const auto list = BoxesFromArray(boxes, "boxes");
        py::array_t<double> out(
            {static_cast<py::ssize_t>(list.size()), py::ssize_t{4}, py::ssize_t{2}});
        auto r = out.mutable_unchecked<3>();
        for (size_t i = 0; i < list.size(); ++i) {
          ValidateBox(list[i], ("boxes[" + std::to_string(i) + "]").c_str());
          const auto c = BoxCorners(list[i]);
          for (size_t k = 0; k < 4; ++k) {
            r(i, k, 0) = c[k].x();
            r(i, k, 1) = c[k].y();
          }
        }
        return out;
      },
      py::arg("boxes"), "numpy form: boxes (N, 5) -> corners (N, 4, 2).");

  m.def("FirstCollision", &FirstCollision, py::arg("ego_per_step"), py::arg("objects_per_step"));
  m.def(
      "FirstCollision",
      [](const Array& ego_per_step, const Array& objects_per_step) {
        return FirstCollision(BoxesFromArray(ego_per_step, "ego_per_step"),
                              ObjectsFromArray(objects_per_step, "objects_per_step"));
      },
      py::arg("ego_per_step"), py::arg("objects_per_step"),
      "numpy form: ego_per_step (T, 5), objects_per_step (O, T, 5); NaN object pose = absent.");
  m.def(
      "CollisionMatrix",
      [](const std::vector<Box2>& ego_per_step,
         const std::vector<std::vector<Box2>>& objects_per_step) {
        return MatrixToArray(CollisionMatrix(ego_per_step, objects_per_step),
                             objects_per_step.size());
      },
      py::arg("ego_per_step"), py::arg("objects_per_step"));
  m.def(
      "CollisionMatrix",
      [](const Array& ego_per_step, const Array& objects_per_step) {
        const auto objects = ObjectsFromArray(objects_per_step, "objects_per_step");
        return MatrixToArray(CollisionMatrix(BoxesFromArray(ego_per_step, "ego_per_step"), objects),
                             objects.size());
      },
      py::arg("ego_per_step"), py::arg("objects_per_step"),
      "Overlap per (step, object) as a bool array (T, O).");

  m.def(
      "CollisionMatrixAt",
      [](const Array& ego_boxes, const Array& objects_per_step,
         const py::array_t<int64_t, py::array::c_style | py::array::forcecast>& step_index) {
        const auto ego = BoxesFromArray(ego_boxes, "ego_boxes");
        CheckShape(objects_per_step, 3, "objects_per_step", "(O, S, 5)");
        if (step_index.ndim() != 1 || static_cast<size_t>(step_index.shape(0)) != ego.size()) {
          throw std::invalid_argument("step_index must have shape (" + std::to_string(ego.size()) +
                                      ",), got " + std::to_string(step_index.size()) + " values");
        }
        const auto num_objects = static_cast<size_t>(objects_per_step.shape(0));
        const auto num_steps = static_cast<py::ssize_t>(objects_per_step.shape(1));
        const double* obj = objects_per_step.data();
        const int64_t* idx = step_index.data();
        for (size_t i = 0; i < ego.size(); ++i) {
          ValidateBox(ego[i], ("ego_boxes[" + std::to_string(i) + "]").c_str());
          if (idx[i] < 0 || idx[i] >= num_steps) {
            throw std::invalid_argument("step_index[" + std::to_string(i) + "] must be in [0, " +
                                        std::to_string(num_steps) + "), got " +
                                        std::to_string(idx[i]));
          }
        }
        py::array_t<bool> out(
            {static_cast<py::ssize_t>(ego.size()), static_cast<py::ssize_t>(num_objects)});
        auto r = out.mutable_unchecked<2>();
        for (size_t o = 0; o < num_objects; ++o) {
          for (py::ssize_t t = 0; t < num_steps; ++t) {
            const Box2 b =
                Row(obj + 5 * (o * static_cast<size_t>(num_steps) + static_cast<size_t>(t)));
            if (IsPresent(b)) {
              ValidateBox(b,
                          ("objects_per_step[" + std::to_string(o) + "][" + std::to_string(t) + "]")
                              .c_str());
            }
          }
        }
        for (size_t i = 0; i < ego.size(); ++i) {
          for (size_t o = 0; o < num_objects; ++o) {
            const Box2 b =
                Row(obj + 5 * (o * static_cast<size_t>(num_steps) + static_cast<size_t>(idx[i])));
            r(i, o) = IsPresent(b) && BoxesOverlap(ego[i], b);
          }
        }
        return out;
      },
      py::arg("ego_boxes"), py::arg("objects_per_step"), py::arg("step_index"),
      "ego_boxes (N, 5) against the objects (O, S, 5) at step step_index[n] (N,): bool (N, O).\n"
      "The batched form of CollisionMatrix for many ego boxes per step (no tiling).");

  py::class_<DrivableArea>(m, "DrivableArea")
      .def(py::init([](const std::vector<Eigen::Matrix<double, Eigen::Dynamic, 2>>& polygons) {
             std::vector<std::vector<Eigen::Vector2d>> polys(polygons.size());
             for (size_t i = 0; i < polygons.size(); ++i) {
               for (Eigen::Index k = 0; k < polygons[i].rows(); ++k) {
                 polys[i].push_back(polygons[i].row(k).transpose());
               }
             }
             return DrivableArea(std::move(polys));
           }),
           py::arg("polygons"), "polygons: list of (Q, 2) arrays, world frame.")
      .def("Contains", &DrivableArea::Contains, py::arg("point"))
      .def("ContainsBox", &DrivableArea::ContainsBox, py::arg("box"))
      .def("CornersInside", &DrivableArea::CornersInside, py::arg("box"))
      .def(
          "CornersInside",
          [](const DrivableArea& area, const Array& boxes) {
            const auto list = BoxesFromArray(boxes, "boxes");
            py::array_t<bool> out({static_cast<py::ssize_t>(list.size()), py::ssize_t{4}});
            auto r = out.mutable_unchecked<2>();
            for (size_t i = 0; i < list.size(); ++i) {
              ValidateBox(list[i], ("boxes[" + std::to_string(i) + "]").c_str());
              const auto c = area.CornersInside(list[i]);
              for (size_t k = 0; k < 4; ++k) r(i, k) = c[k];
            }
            return out;
          },
          py::arg("boxes"), "numpy form: boxes (N, 5) -> bool (N, 4).")
      .def_property_readonly("num_polygons", &DrivableArea::num_polygons);
}

}  // namespace sng::collision
