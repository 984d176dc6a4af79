#include "collision/collision.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <Eigen/Geometry>

namespace sng::collision {
namespace {

// Height of the extruded 2-D boxes handed to FCL; any positive value works since all boxes
// share z = 0.
constexpr double kExtrusionHeightM = 1.0;

[[noreturn]] void Throw(const std::string& name, const char* field, double value,
                        const char* rule) {
  std::ostringstream msg;
  msg << name << "." << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

void ValidateExtent(const Box2& box, const std::string& name) {
  if (!(std::isfinite(box.length) && box.length > 0.0)) {
    Throw(name, "length", box.length, "finite and > 0");
  }
  if (!(std::isfinite(box.width) && box.width > 0.0)) {
    Throw(name, "width", box.width, "finite and > 0");
  }
}

double HalfDiagonal(const Box2& b) {
  return 0.5 * std::sqrt(b.length * b.length + b.width * b.width);
}

// Half extents of the axis-aligned bounding box of an oriented box.
double HalfExtentX(const Box2& b) {
  return 0.5 * (b.length * std::abs(std::cos(b.yaw)) + b.width * std::abs(std::sin(b.yaw)));
}
double HalfExtentY(const Box2& b) {
  return 0.5 * (b.length * std::abs(std::sin(b.yaw)) + b.width * std::abs(std::cos(b.yaw)));
}

fcl::Transform3d Pose(const Box2& b) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.translation() = Eigen::Vector3d(b.x, b.y, 0.0);
  t.linear() = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

// Overlap of two already validated boxes: bounding circles and axis-aligned bounds first (exact
// rejections), FCL's box-box test after.
bool OverlapUnchecked(const Box2& a, const Box2& b) {
  const double reach = HalfDiagonal(a) + HalfDiagonal(b);
  const double dx = a.x - b.x;
  const double dy = a.y - b.y;
  if (dx * dx + dy * dy > reach * reach) return false;
  // Axis-aligned bounds: exact rejection for boxes side by side in parallel lanes.
  if (std::abs(dx) > HalfExtentX(a) + HalfExtentX(b)) return false;
  if (std::abs(dy) > HalfExtentY(a) + HalfExtentY(b)) return false;
  const fcl::Boxd shape_a(a.length, a.width, kExtrusionHeightM);
  const fcl::Boxd shape_b(b.length, b.width, kExtrusionHeightM);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&shape_a, Pose(a), &shape_b, Pose(b), request, result);
  return result.isCollision();
}

void ValidateInputs(const std::vector<Box2>& ego_per_step,
                    const std::vector<std::vector<Box2>>& objects_per_step) {
  for (size_t t = 0; t < ego_per_step.size(); ++t) {
    ValidateBox(ego_per_step[t], ("ego_per_step[" + std::to_string(t) + "]").c_str());
  }
  for (size_t o = 0; o < objects_per_step.size(); ++o) {
    const auto& row = objects_per_step[o];
    if (row.size() != ego_per_step.size()) {
      std::ostringstream msg;
      msg << "objects_per_step[" << o << "] must have " << ego_per_step.size()
          << " steps (one per ego step), got " << row.size();
      throw std::invalid_argument(msg.str());
    }
    for (size_t t = 0; t < row.size(); ++t) {
      ValidateExtent(row[t],
                     "objects_per_step[" + std::to_string(o) + "][" + std::to_string(t) + "]");
    }
  }
}

}  // namespace

void ValidateBox(const Box2& box, const char* name) {
  // Fast path first: the checks run once per pair in the batched forms.
  if (std::isfinite(box.x) && std::isfinite(box.y) && std::isfinite(box.yaw) &&
      std::isfinite(box.length) && box.length > 0.0 && std::isfinite(box.width) &&
      box.width > 0.0) {
    return;
  }
  const std::string n(name);
  if (!std::isfinite(box.x)) Throw(n, "x", box.x, "finite");
  if (!std::isfinite(box.y)) Throw(n, "y", box.y, "finite");
  if (!std::isfinite(box.yaw)) Throw(n, "yaw", box.yaw, "finite");
  ValidateExtent(box, n);
}

bool IsPresent(const Box2& box) {
  return !std::isnan(box.x) && !std::isnan(box.y) && !std::isnan(box.yaw);
}

std::array<Eigen::Vector2d, 4> BoxCorners(const Box2& box) {
  const Eigen::Vector2d c(box.x, box.y);
  const Eigen::Vector2d heading(std::cos(box.yaw), std::sin(box.yaw));
  const Eigen::Vector2d left(-heading.y(), heading.x());
  const Eigen::Vector2d f = 0.5 * box.length * heading;
  const Eigen::Vector2d l = 0.5 * box.width * left;
  return {c + f + l, c - f + l, c - f - l, c + f - l};
}

bool BoxesOverlap(const Box2& a, const Box2& b) {
  ValidateBox(a, "a");
  ValidateBox(b, "b");
  return OverlapUnchecked(a, b);
}

bool BoxesOverlapUnchecked(const Box2& a, const Box2& b) { return OverlapUnchecked(a, b); }

std::optional<CollisionHit> FirstCollision(const std::vector<Box2>& ego_per_step,
                                           const std::vector<std::vector<Box2>>& objects_per_step) {
  ValidateInputs(ego_per_step, objects_per_step);
  for (size_t t = 0; t < ego_per_step.size(); ++t) {
    for (size_t o = 0; o < objects_per_step.size(); ++o) {
      const Box2& object = objects_per_step[o][t];
      if (IsPresent(object) && OverlapUnchecked(ego_per_step[t], object)) {
        return CollisionHit{static_cast<int>(t), static_cast<int>(o)};
      }
    }
  }
  return std::nullopt;
}

std::vector<std::vector<bool>> CollisionMatrix(
    const std::vector<Box2>& ego_per_step, const std::vector<std::vector<Box2>>& objects_per_step) {
  ValidateInputs(ego_per_step, objects_per_step);
  std::vector<std::vector<bool>> hits(ego_per_step.size(),
                                      std::vector<bool>(objects_per_step.size(), false));
  for (size_t t = 0; t < ego_per_step.size(); ++t) {
    for (size_t o = 0; o < objects_per_step.size(); ++o) {
      const Box2& object = objects_per_step[o][t];
      hits[t][o] = IsPresent(object) && OverlapUnchecked(ego_per_step[t], object);
    }
  }
  return hits;
}

}  // namespace sng::collision
