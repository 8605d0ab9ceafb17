#pragma once

namespace ems::analysis {

struct Interval {
  double low = 0.0;
  double high = 0.0;
};

// Wilson score interval of a binomial proportion (z = 1.96 gives 95 %). Empty for 0 trials
// ({0, 1}). Throws std::invalid_argument if successes > trials or either is negative.
Interval WilsonInterval(int successes, int trials, double z = 1.959963984540054);

}  // namespace ems::analysis
