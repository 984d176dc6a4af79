// sng_planner: the SNG planner node.
//
//   sng_planner --lcm [--config FILE] [--model FILE] [--url URL] [--threads N]
//   sng_planner --replay LOG --out LOG2 [--config FILE] [--model FILE] [--benchmark]
//   sng_planner --benchmark [--iterations N] [--config FILE] [--model FILE]
//   sng_planner --print-config [--config FILE]
//   sng_planner --help
//
// --lcm serves live on the bus (prints "ready" once subscribed, exits 0 on SIGINT/SIGTERM).
// --replay plans over a recorded log as fast as possible and writes inputs + outputs to LOG2.
// --benchmark prints per-stage latency percentiles (over a synthetic scene, or over the replay).
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "runtime/explainer.h"
#include "runtime/planner_node.h"
#include "runtime/synthetic_scene.h"

namespace {

volatile int g_stop = 0;
void OnSignal(int /*sig*/) { g_stop = 1; }

struct Options {
  bool lcm = false, benchmark = false, print_config = false;
  std::string config, model, url, replay, out;
  int threads = 0;       // 0 = from config
  int iterations = 300;  // --benchmark without --replay
  bool url_set = false;
  bool verbose = false;
};

const char kUsage[] =
    "usage: sng_planner --lcm [--config FILE] [--model FILE] [--url URL] [--threads N]\n"
    "       sng_planner --replay LOG --out LOG2 [--config FILE] [--model FILE] [--benchmark]\n"
    "       sng_planner --benchmark [--iterations N] [--config FILE] [--model FILE]\n"
    "       sng_planner --print-config [--config FILE]\n"
    "       sng_planner --help\n";

const char kHelp[] =
    "\n"
    "The SNG planner node: ego state, route, front camera, objects and traffic lights in over\n"
    "LCM; trajectory, SNG and status out, every cycle (cpp/runtime/README.md).\n"
    "\n"
    "modes (exactly one):\n"
    "  --lcm              serve live on the bus; prints 'sng_planner: ready ...' on stdout once\n"
    "                     subscribed, exits 0 on SIGINT / SIGTERM\n"
    "  --replay LOG       plan over a recorded lcm-logger log as fast as possible; needs --out\n"
    "  --benchmark        per-stage latency percentiles over a synthetic scene (with --replay:\n"
    "                     over the replay)\n"
    "  --print-config     print the effective configuration (the --config file format) and exit\n"
    "options:\n"
    "  --config FILE      'key = value' lines over the defaults (keys: --print-config)\n"
    "  --model FILE       TorchScript model file; overrides model_path\n"
    "  --url URL          LCM URL; overrides lcm_url (recv_buf_size=lcm_recv_buf_bytes is added\n"
    "                     to a udpm URL that does not set it)\n"
    "  --threads N        libtorch intra-op threads; overrides num_threads\n"
    "  --out LOG2         --replay: the log of inputs and published outputs\n"
    "  --iterations N     --benchmark without --replay: cycles to time (default 300)\n"
    "  --verbose          full error texts (e.g. libtorch's stack trace when a model file does "
    "not\n"
    "                     load), not only their first line\n"
    "  -h, --help         this text\n"
    "exit codes: 0 done or stopped by a signal, 1 fatal at run time (e.g. an LCM URL that does\n"
    "not open), 2 bad arguments or configuration, 3 the model cannot be loaded.\n";

[[noreturn]] void Usage(const std::string& error) {
  std::cerr << "sng_planner: " << error << "\n" << kUsage;
  std::exit(2);
}

// The first line of an error text: libtorch's messages carry a stack trace after it.
std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

int ParseInt(const std::string& flag, const std::string& v) {
  try {
    size_t used = 0;
    const int n = std::stoi(v, &used);
    if (used == v.size()) return n;
  } catch (const std::exception&) {
  }
  Usage(flag + " expects an integer, got '" + v + "'");
}

Options ParseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--lcm") {
      o.lcm = true;
    } else if (a == "--benchmark") {
      o.benchmark = true;
    } else if (a == "--print-config") {
      o.print_config = true;
    } else if (a == "--config") {
      o.config = value();
    } else if (a == "--model") {
      o.model = value();
    } else if (a == "--url") {
      o.url = value();
      o.url_set = true;
    } else if (a == "--replay") {
      o.replay = value();
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--threads") {
      o.threads = ParseInt(a, value());
    } else if (a == "--iterations") {
      o.iterations = ParseInt(a, value());
    } else if (a == "--verbose") {
      o.verbose = true;
    } else if (a == "--help" || a == "-h") {
      std::cout << kUsage << kHelp;
      std::exit(0);
    } else {
      Usage("unknown argument '" + a + "'");
    }
  }
  const int modes = int(o.lcm) + int(!o.replay.empty()) + int(o.print_config) +
                    int(o.benchmark && o.replay.empty());
  if (modes != 1) Usage("choose exactly one of --lcm, --replay, --benchmark, --print-config");
  if (!o.replay.empty() && o.out.empty()) Usage("--replay needs --out LOG2");
  if (o.iterations < 1) Usage("--iterations must be >= 1");
  return o;
}

// Collects per-stage samples and prints percentiles.
class LatencyTable {
 public:
  void Add(const std::string& stage, double ms) {
    if (samples_.find(stage) == samples_.end()) order_.push_back(stage);
    samples_[stage].push_back(ms);
  }
  void Add(const sng::runtime::PlannerOutput& out, double cycle_ms, double receive_ms) {
    double model_ms = 0;
    if (receive_ms >= 0) Add("receive", receive_ms);
    for (const auto& st : out.stages) {
      Add(st.name, st.ms);
      if (st.name == "model") model_ms = st.ms;
    }
    const double cycle = cycle_ms + std::max(0.0, receive_ms);
    Add("cycle", cycle);
    Add("cycle_except_model", cycle - model_ms);
  }
  void Print(std::ostream& os) const {
    os << std::left << std::setw(20) << "stage" << std::right << std::setw(8) << "n"
       << std::setw(10) << "p50_ms" << std::setw(10) << "p90_ms" << std::setw(10) << "p99_ms"
       << std::setw(10) << "max_ms"
       << "\n";
    for (const auto& name : order_) {
      std::vector<double> v = samples_.at(name);
      std::sort(v.begin(), v.end());
      auto pct = [&v](double p) {
        const size_t i = static_cast<size_t>(std::ceil(p / 100.0 * v.size())) - 1;
        return v[std::min(i, v.size() - 1)];
      };
      os << std::left << std::setw(20) << name << std::right << std::setw(8) << v.size()
         << std::fixed << std::setprecision(3) << std::setw(10) << pct(50) << std::setw(10)
         << pct(90) << std::setw(10) << pct(99) << std::setw(10) << v.back() << "\n";
    }
  }

 private:
  std::vector<std::string> order_;
  std::map<std::string, std::vector<double>> samples_;
};

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

int RunBenchmark(const sng::runtime::PlannerParams& params, sng::runtime::TrajectoryModel* model,
                 int iterations, sng::runtime::Explainer* explainer) {
  using sng::runtime::PlannerNode;
  size_t published_bytes = 0;
  LatencyTable explain_table;  // explanations: generation time and tokens, from the messages
  int explain_invalid = 0;
  PlannerNode node(
      params, model,
      [&](const std::string& channel, const std::vector<uint8_t>& d, int64_t) {
        published_bytes += d.size();
        sng::explanation_t e;
        if (channel == params.channel_explanation &&
            e.decode(d.data(), 0, static_cast<int>(d.size())) >= 0) {
          explain_table.Add("explain_generate", e.generate_ms);
          explain_table.Add("explain_tokens", e.num_tokens);
          if (!e.valid) ++explain_invalid;
        }
      },
      &std::cerr);
  if (explainer != nullptr) node.SetExplainer(explainer, true);
  LatencyTable table;
  int64_t now = PlannerNode::WallUtime();
  const int warmup = std::min(10, iterations);
  int not_ok = 0;
  for (int i = 0; i < warmup + iterations; ++i) {
    now += 100000;
    const auto sc = sng::runtime::MakeSyntheticScene(now);
    const std::vector<std::vector<uint8_t>> bufs = {Encode(sc.ego_state), Encode(sc.route),
                                                    Encode(sc.image), Encode(sc.objects)};
    const auto t0 = std::chrono::steady_clock::now();
    node.OnMessage(params.channel_ego_state, bufs[0].data(), static_cast<int>(bufs[0].size()), now);
    node.OnMessage(params.channel_route, bufs[1].data(), static_cast<int>(bufs[1].size()), now);
    node.OnMessage(params.channel_image, bufs[2].data(), static_cast<int>(bufs[2].size()), now);
    node.OnMessage(params.channel_objects, bufs[3].data(), static_cast<int>(bufs[3].size()), now);
    if (model->metadata().reads_front_narrow) {  // the synthetic picture stands in for it
      node.OnMessage(params.channel_image_front_narrow, bufs[2].data(),
                     static_cast<int>(bufs[2].size()), now);
    }
    const auto t1 = std::chrono::steady_clock::now();
    const sng::runtime::PlannerOutput out = node.Step(now);
    const auto t2 = std::chrono::steady_clock::now();
    if (out.status != sng::runtime::PlanStatus::kOk) ++not_ok;
    if (i >= warmup) {
      table.Add(out, std::chrono::duration<double, std::milli>(t2 - t1).count(),
                std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
  }
  node.FlushExplanation(now);
  std::cout << "sng_planner --benchmark: model '" << model->metadata().name << "', "
            << params.num_threads << " threads, " << iterations
            << " cycles over the synthetic scene (512x256 JPEG, 8 objects)"
            << (explainer != nullptr ? ", explanations on (worker thread)" : "") << "\n";
  table.Print(std::cout);
  if (explainer != nullptr) {
    std::cout << "explanations of '" << params.explain_question << "' (" << explain_invalid
              << " invalid); explain_tokens in tokens, not ms:\n";
    explain_table.Print(std::cout);
  }
  if (not_ok > 0) {
    std::cerr << "sng_planner: " << not_ok << " benchmark cycles were not OK\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = ParseArgs(argc, argv);
  sng::runtime::PlannerParams params;
  try {
    if (!opt.config.empty()) params = sng::runtime::LoadPlannerParams(opt.config);
    if (!opt.model.empty()) params.model_path = opt.model;
    if (opt.url_set) params.lcm_url = opt.url;
    if (opt.threads != 0) params.num_threads = opt.threads;
    sng::runtime::ValidatePlannerParams(params);
  } catch (const std::exception& e) {
    std::cerr << "sng_planner: bad configuration: " << e.what() << "\n";
    return 2;
  }
  if (opt.print_config) {
    std::cout << sng::runtime::FormatPlannerParams(params);
    return 0;
  }

  std::unique_ptr<sng::runtime::TrajectoryModel> model;
  try {
    model = sng::runtime::LoadTorchScriptModel(params.model_path, params.num_threads,
                                               params.model_optimize);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    const bool cut = !opt.verbose && what.find('\n') != std::string::npos;
    std::cerr << "sng_planner: cannot load the model: " << (cut ? FirstLine(what) : what)
              << (cut ? " (--verbose: the full error)" : "") << "\n";
    return 3;
  }
  const std::string mismatch = sng::runtime::VehicleMismatch(
      model->metadata(), params.ego_length_m, params.ego_width_m, params.ego_rear_axle_to_center_m);
  if (!mismatch.empty()) std::cerr << "sng_planner: warning: " << mismatch << "\n";

  // The explanation channel: the file's QA methods in a module of their own.
  std::unique_ptr<sng::runtime::AnswerModel> answer_model;
  std::unique_ptr<sng::runtime::Explainer> explainer;
  if (params.explain_rate_hz > 0) {
    try {
      answer_model = sng::runtime::LoadTorchScriptAnswerModel(params.model_path);
      explainer = std::make_unique<sng::runtime::Explainer>(
          answer_model.get(), params.explain_question, params.explain_max_tokens);
    } catch (const std::exception& e) {
      std::cerr << "sng_planner: explain_rate_hz = " << params.explain_rate_hz
                << " but the model cannot explain: " << FirstLine(e.what()) << "\n";
      return 3;
    }
  }

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    if (opt.lcm) {
      const std::string url = sng::runtime::EffectiveLcmUrl(params);
      lcm::LCM bus(url);
      if (!bus.good()) {
        std::cerr << "sng_planner: cannot open LCM url '" << url << "'\n";
        return 1;
      }
      sng::runtime::PlannerNode node(
          params, model.get(),
          [&bus](const std::string& ch, const std::vector<uint8_t>& d, int64_t) {
            bus.publish(ch, d.data(), static_cast<unsigned int>(d.size()));
          },
          &std::cerr);
      if (explainer != nullptr) node.SetExplainer(explainer.get(), true);
      node.Subscribe(&bus);
      std::cout << "sng_planner: ready (model '" << model->metadata().name << "', "
                << params.rate_hz << " Hz, " << params.num_threads << " threads, publishing "
                << params.channel_trajectory << " on " << url << ")" << std::endl;
      const int64_t cycles = sng::runtime::RunLive(&bus, &node, params, &g_stop);
      std::cerr << "sng_planner: stopped after " << cycles << " cycles ("
                << node.counters().num_invalid << " invalid, " << node.counters().num_fallback
                << " fallback)" << std::endl;
      return 0;
    }
    if (!opt.replay.empty()) {
      LatencyTable table;
      const auto stats = sng::runtime::RunReplay(
          opt.replay, opt.out, params, model.get(), &std::cerr,
          [&](const sng::runtime::PlannerOutput& o, double ms) { table.Add(o, ms, -1.0); },
          explainer.get());
      std::cout << "sng_planner --replay: " << stats.events_in << " input events, " << stats.cycles
                << " cycles -> " << opt.out << std::endl;
      if (opt.benchmark) table.Print(std::cout);
      return 0;
    }
    return RunBenchmark(params, model.get(), opt.iterations, explainer.get());
  } catch (const std::exception& e) {
    std::cerr << "sng_planner: fatal: "
              << (opt.verbose ? std::string(e.what()) : FirstLine(e.what())) << "\n";
    return 1;
  }
}
