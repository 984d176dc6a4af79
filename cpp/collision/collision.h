// Oriented 2-D boxes and their collisions over time (FCL narrow phase behind a circle test).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace sng::collision {

// An oriented rectangle: centre pose and extent, in the world or any common frame.
struct Box2 {
  double x = 0.0;       // [m] centre
  double y = 0.0;       // [m] centre
  double yaw = 0.0;     // [rad] counter-clockwise from +x, direction of `length`
  double length = 0.0;  // [m] extent along yaw, > 0
  double width = 0.0;   // [m] extent across yaw, > 0
};

// First collision found by FirstCollision: the earliest step, and at that step the lowest
// object index.
struct CollisionHit {
  int step = 0;
  int object = 0;
};

// Throws std::invalid_argument naming `name`.field and its value when a field is not finite or
// an extent is not positive.
void ValidateBox(const Box2& box, const char* name);

// True when the box pose (x, y, yaw) is all NaN-free; objects use NaN poses for "absent".
bool IsPresent(const Box2& box);

// The four corners, counter-clockwise from front-left: FL, RL, RR, FR.
std::array<Eigen::Vector2d, 4> BoxCorners(const Box2& box);

// True when the two boxes overlap (interiors intersect; exact touching may go either way).
// Throws std::invalid_argument on an invalid box.
bool BoxesOverlap(const Box2& a, const Box2& b);

// BoxesOverlap without the input checks, for loops over boxes already checked with ValidateBox
// (the PDM score's per-step metrics): bounding circles and axis-aligned bounds first (exact
// rejections), FCL's box-box test after.
bool BoxesOverlapUnchecked(const Box2& a, const Box2& b);

// Earliest step at which the ego box overlaps an object box. objects_per_step is indexed
// [object][step] and every object row must have ego_per_step.size() steps. An object whose pose at
// a step is NaN is absent at that step. Throws std::invalid_argument on a size mismatch, a
// non-finite ego box, or a non-positive / non-finite extent.
std::optional<CollisionHit> FirstCollision(const std::vector<Box2>& ego_per_step,
                                           const std::vector<std::vector<Box2>>& objects_per_step);

// Overlap of every (step, object) pair: result[step][object]. Same inputs and errors as
// FirstCollision.
std::vector<std::vector<bool>> CollisionMatrix(
    const std::vector<Box2>& ego_per_step, const std::vector<std::vector<Box2>>& objects_per_step);

}  // namespace sng::collision
