// lcm_echo: decode every project LCM type and publish it again.
//
//   lcm_echo --url udpm://239.255.76.67:7701?ttl=0 [--prefix TEST_] [--count N]
//
// For each type T it subscribes to <prefix>IN_T, decodes the message into the C++ struct,
// copies the struct and publishes the copy on <prefix>OUT_T. It prints "ready" once subscribed
// and exits after N echoed messages (0 = run until SIGINT/SIGTERM).
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "sng/ego_state_t.hpp"
#include "sng/explanation_t.hpp"
#include "sng/image_t.hpp"
#include "sng/object_list_t.hpp"
#include "sng/planner_status_t.hpp"
#include "sng/route_lanes_t.hpp"
#include "sng/route_t.hpp"
#include "sng/sng_t.hpp"
#include "sng/traffic_light_list_t.hpp"
#include "sng/trajectory_t.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int /*sig*/) { g_stop = 1; }

struct Options {
  std::string url;
  std::string prefix = "TEST_";
  long count = 0;
};

constexpr char kUsage[] =
    "usage: lcm_echo [--url URL] [--prefix PREFIX] [--count N]\n"
    "\n"
    "Decodes every project LCM type T received on <prefix>IN_T, copies the struct and publishes\n"
    "the copy on <prefix>OUT_T; prints \"ready\" once subscribed (the LCM contract test).\n"
    "\n"
    "  -h, --help       this help, then exit 0\n"
    "  --url URL        LCM provider URL, e.g. udpm://239.255.76.67:7701?ttl=0 (default: LCM's\n"
    "                   default, the LCM_DEFAULT_URL environment variable)\n"
    "  --prefix PREFIX  channel prefix (default TEST_)\n"
    "  --count N        exit after N echoed messages (default 0: run until SIGINT/SIGTERM)\n";

Options ParseArgs(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      std::exit(0);
    }
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "lcm_echo: " << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--url") {
      opt.url = value();
    } else if (arg == "--prefix") {
      opt.prefix = value();
    } else if (arg == "--count") {
      opt.count = std::stol(value());
    } else {
      std::cerr << "lcm_echo: unknown argument '" << arg << "' (--help lists the options)\n";
      std::exit(2);
    }
  }
  return opt;
}

class Echo {
 public:
  Echo(lcm::LCM* lcm, std::string prefix) : lcm_(lcm), prefix_(std::move(prefix)) {}

  template <typename T>
  void Add(const std::string& type_name) {
    const std::string out = prefix_ + "OUT_" + type_name;
    lcm_->subscribe<T>(prefix_ + "IN_" + type_name,
                       [this, out](const lcm::ReceiveBuffer*, const std::string&, const T* msg) {
                         const T copy = *msg;  // decoded struct, re-encoded by publish()
                         lcm_->publish(out, &copy);
                         ++echoed_;
                       });
  }

  long echoed() const { return echoed_; }

 private:
  lcm::LCM* lcm_;
  std::string prefix_;
  long echoed_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const Options opt = ParseArgs(argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  lcm::LCM lcm(opt.url);
  if (!lcm.good()) {
    std::cerr << "lcm_echo: cannot open LCM url '" << opt.url << "'\n";
    return 1;
  }
  Echo echo(&lcm, opt.prefix);
  echo.Add<sng::ego_state_t>("ego_state_t");
  echo.Add<sng::route_t>("route_t");
  echo.Add<sng::image_t>("image_t");
  echo.Add<sng::object_list_t>("object_list_t");
  echo.Add<sng::trajectory_t>("trajectory_t");
  echo.Add<sng::sng_t>("sng_t");
  echo.Add<sng::planner_status_t>("planner_status_t");
  echo.Add<sng::explanation_t>("explanation_t");
  echo.Add<sng::traffic_light_list_t>("traffic_light_list_t");
  echo.Add<sng::route_lanes_t>("route_lanes_t");
  std::cout << "ready" << std::endl;

  while (!g_stop && (opt.count == 0 || echo.echoed() < opt.count)) {
    lcm.handleTimeout(100);
  }
  return 0;
}
