// Cost of the PDM score's plan-tracking simulation: B references of 41 steps (4 s at 10 Hz), the
// batch one scene's reference planner (15 proposals) or a whole evaluation (B = 1000) needs.
// For scale in the same run: BM_LqrGainTable, the gain table a Tracker computes once.
// BM_CollisionScores: NC / TTC / DAC of B plans of one scene with 12 vehicles on a two-lane road
// (the work of one sng._pdm.CollisionScorer.Score call; B = 16: a scene's 15 reference proposals
// and one plan).
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "pdm/collision_metrics.h"
#include "pdm/tracker.h"

namespace sng::pdm {
namespace {

constexpr int kSteps = 41;

// Gently curving references at 3..15 m/s.
Reference Curves(int b) {
  Reference r;
  for (RowMatrix* m : {&r.x, &r.y, &r.yaw, &r.speed, &r.accel, &r.curvature}) {
    m->setZero(b, kSteps);
  }
  for (int i = 0; i < b; ++i) {
    const double v = 3.0 + 12.0 * (i % 7) / 6.0;
    const double kappa = 0.002 * ((i % 5) - 2);
    for (int k = 0; k < kSteps; ++k) {
      const double s = v * 0.1 * k;
      r.x(i, k) = s;
      r.y(i, k) = 0.5 * kappa * s * s;
      r.yaw(i, k) = kappa * s;
      r.speed(i, k) = v;
      r.curvature(i, k) = kappa;
    }
  }
  return r;
}

void BM_LqrGainTable(benchmark::State& state) {
  const TrackerParams p;
  for (auto _ : state) benchmark::DoNotOptimize(LqrGainTable(p));
}
BENCHMARK(BM_LqrGainTable);

// Args: B plans, actuator lag (1: the default time constants, 0: none, the former tracker).
void BM_Simulate(benchmark::State& state) {
  const int b = static_cast<int>(state.range(0));
  const Reference r = Curves(b);
  const Eigen::VectorXd v = r.speed.col(0);
  const Eigen::VectorXd accel = Eigen::VectorXd::Constant(b, 0.5);
  const Eigen::VectorXd steer = Eigen::VectorXd::Constant(b, 0.02);
  TrackerParams params;
  if (state.range(1) == 0) params.accel_time_constant_s = params.steering_time_constant_s = 0.0;
  const Tracker tracker{params};
  for (auto _ : state) benchmark::DoNotOptimize(tracker.Simulate(r, v, accel, steer));
  state.SetItemsProcessed(state.iterations() * b);  // plans simulated
}
BENCHMARK(BM_Simulate)->ArgsProduct({{1, 16, 1000}, {0, 1}})->ArgNames({"plans", "lag"});

void BM_CollisionScores(benchmark::State& state) {
  const int b = static_cast<int>(state.range(0));
  collision::DrivableArea area({{{-50, -1.75}, {350, -1.75}, {350, 5.25}, {-50, 5.25}}});
  Points2 lane0(2, 2), lane1(2, 2);
  lane0 << -50, 0, 350, 0;
  lane1 << -50, 3.5, 350, 3.5;
  SceneGeometry geometry(std::move(area), {lane0, lane1}, {false, false}, 1.75);
  // 12 vehicles spread over both lanes, 2..13 m/s, some ahead of and some behind the ego.
  std::vector<std::vector<collision::Box2>> objects(12, std::vector<collision::Box2>(kSteps));
  Eigen::MatrixXd speed(12, kSteps);
  for (int o = 0; o < 12; ++o) {
    const double v = 2.0 + o;
    for (int t = 0; t < kSteps; ++t) {
      objects[o][t] = {-30.0 + 11.0 * o + v * 0.1 * t, 3.5 * (o % 2), 0.0, 4.5, 1.9};
      speed(o, t) = v;
    }
  }
  CollisionMetricParams params;
  params.ttc_horizons_s = {0.0, 0.3, 0.6, 0.9};
  params.ttc_horizon_steps = {0, 3, 6, 9};
  const CollisionScorer scorer(std::move(geometry), objects, speed, std::vector<bool>(12, false),
                               params);
  // Plans at 3..15 m/s, some drifting across the lane line.
  std::vector<std::vector<collision::Box2>> ego(b, std::vector<collision::Box2>(kSteps));
  Eigen::MatrixXd ego_speed(b, kSteps);
  for (int i = 0; i < b; ++i) {
    const double v = 3.0 + 12.0 * (i % 7) / 6.0;
    for (int t = 0; t < kSteps; ++t) {
      ego[i][t] = {1.4 + v * 0.1 * t, 0.05 * (i % 4) * t * 0.1 * v, 0.0, 4.9, 1.9};
      ego_speed(i, t) = v;
    }
  }
  for (auto _ : state) benchmark::DoNotOptimize(scorer.Score(ego, ego_speed));
  state.SetItemsProcessed(state.iterations() * b);  // plans scored
}
BENCHMARK(BM_CollisionScores)->Arg(1)->Arg(16)->Arg(1000);

}  // namespace
}  // namespace sng::pdm

BENCHMARK_MAIN();
