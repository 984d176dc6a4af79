#include "runtime/synthetic_scene.h"

#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sng/maneuver_t.hpp"

namespace sng {
namespace runtime {

SyntheticScene MakeSyntheticScene(int64_t utime, int image_width, int image_height,
                                  int num_objects) {
  SyntheticScene sc;
  ego_state_t& e = sc.ego_state;
  e.utime = utime;
  e.x = 0;
  e.y = 0;
  e.yaw = 0;
  e.vx = 10.0;
  e.vy = 0;
  e.ax = 0;
  e.ay = 0;
  e.yaw_rate = 0;

  route_t& r = sc.route;
  r.utime = utime;
  r.route_id = 1;
  for (int i = -50; i <= 150; ++i) {  // east, 1 m apart
    r.x.push_back(i);
    r.y.push_back(0);
  }
  const double radius = 10.0;  // left turn: quarter circle, then north
  for (int k = 1; k <= 15; ++k) {
    const double a = (M_PI / 2) * k / 15.0;
    r.x.push_back(150 + radius * std::sin(a));
    r.y.push_back(radius * (1 - std::cos(a)));
  }
  for (int i = 1; i <= 100; ++i) {
    r.x.push_back(150 + radius);
    r.y.push_back(radius + i);
  }
  r.num_points = static_cast<int32_t>(r.x.size());
  r.destination_s = 0;  // polyline length (the arc's chords are a little shorter than the arc)
  for (size_t i = 1; i < r.x.size(); ++i) {
    r.destination_s += std::hypot(r.x[i] - r.x[i - 1], r.y[i] - r.y[i - 1]);
  }
  maneuver_t turn;
  turn.s = 200.0;
  turn.action = maneuver_t::ACTION_TURN_LEFT;
  turn.hint = maneuver_t::HINT_NONE;
  turn.roundabout_exit = 0;
  maneuver_t arrive;
  arrive.s = r.destination_s;
  arrive.action = maneuver_t::ACTION_NONE;
  arrive.hint = maneuver_t::HINT_NONE;
  arrive.roundabout_exit = 0;
  r.maneuvers = {turn, arrive};
  r.num_maneuvers = 2;

  cv::Mat bgr(image_height, image_width, CV_8UC3);
  for (int y = 0; y < image_height; ++y) {
    for (int x = 0; x < image_width; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x * 255 / image_width),
                                          static_cast<uint8_t>(y * 255 / image_height),
                                          static_cast<uint8_t>((x ^ y) & 0xFF));
    }
  }
  cv::rectangle(bgr, cv::Rect(image_width / 3, image_height / 2, image_width / 3, image_height / 4),
                cv::Scalar(40, 40, 40), cv::FILLED);
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
  image_t& im = sc.image;
  im.utime = utime;
  im.camera_name = "front";
  im.width = image_width;
  im.height = image_height;
  im.encoding = image_t::ENCODING_JPEG;
  im.data.assign(jpeg.begin(), jpeg.end());
  im.size = static_cast<int32_t>(im.data.size());

  object_list_t& ol = sc.objects;
  ol.utime = utime;
  for (int i = 0; i < num_objects; ++i) {
    object_t o;
    o.id = 100 + i;
    o.object_class = object_t::CLASS_VEHICLE;
    o.x = 10.0 + 12.0 * i;
    o.y = (i % 2 == 0) ? 6.0 : -6.0;
    o.yaw = 0;
    o.length = 4.5;
    o.width = 1.9;
    o.height = 1.5;
    o.vx = 0;
    o.vy = 0;
    ol.objects.push_back(o);
  }
  ol.num_objects = static_cast<int32_t>(ol.objects.size());
  return sc;
}

}  // namespace runtime
}  // namespace sng
