#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ems::procs {

// A bad network link, modelled in user space (the kernel here has no netem): each
// datagram is lost, delivered once or delivered twice, each copy after its own delay.
struct ImpairmentConfig {
  double delay_ms = 0;   // mean one-way delay
  double jitter_ms = 0;  // std of a normal added to it (a copy never arrives before it was sent)
  double loss = 0;       // probability that a datagram is dropped
  double duplicate = 0;  // probability that a delivered datagram arrives a second time
  double reorder = 0;    // probability that a copy is held back reorder_extra_ms more, so later ones overtake it
  double reorder_extra_ms = 20;
  uint64_t seed = 1;

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("delay_ms", &delay_ms);
    archive->Visit("jitter_ms", &jitter_ms);
    archive->Visit("loss", &loss);
    archive->Visit("duplicate", &duplicate);
    archive->Visit("reorder", &reorder);
    archive->Visit("reorder_extra_ms", &reorder_extra_ms);
    archive->Visit("seed", &seed);
  }
};

// Throws std::invalid_argument naming the field when a value is out of range
// (negative times, probabilities outside [0, 1]).
void ValidateImpairment(const ImpairmentConfig& config);

// What happens to one datagram: the delays (ms after it was received) of the copies that
// get through; empty when it is lost.
struct ImpairmentFate {
  std::vector<double> delays_ms;
  bool lost = false;
  bool duplicated = false;
  int reordered = 0;  // copies held back
};

// The fate of datagram `index` (0, 1, ... per link and channel) on `link`/`channel`: a
// pure function of the seed and those three, so a run's impairments do not depend on
// thread timing, and two runs with one seed drop the same datagrams.
ImpairmentFate FateOf(const ImpairmentConfig& config, const std::string& link, const std::string& channel,
                      uint64_t index);

}  // namespace ems::procs
