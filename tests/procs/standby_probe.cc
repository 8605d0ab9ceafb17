// A stand-in for a policy process in the supervisor's standby test: it waits for its
// promotion as ems_policy does (AwaitPromotionIfStandby), then writes DIR/active.<pid>
// holding its EMS_INCARNATION, and runs until SIGINT/SIGTERM.
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "procs/runtime/node/lcm_node.h"

namespace {
volatile sig_atomic_t stop = 0;
void OnStop(int) { stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  if (!ems::procs::AwaitPromotionIfStandby()) return 0;
  signal(SIGINT, OnStop);
  signal(SIGTERM, OnStop);
  const char* incarnation = std::getenv("EMS_INCARNATION");
  std::ofstream(std::string(argv[1]) + "/active." + std::to_string(getpid())) << (incarnation ? incarnation : "?");
  while (!stop) pause();
  return 0;
}
