// Known answers for the switcher's Eigen networks: analytic gradients equal finite
// differences, NoisyNet noise has its factorised structure and statistics, evaluation
// is deterministic, and the dueling head keeps mean_a Q(s, a) = V(s).
#include <cmath>

#include <gtest/gtest.h>

#include "learning/rl/nn.h"

namespace ems::learning::rl {
namespace {

// A scalar loss of the outputs with known gradient: sum of c (.) y.
double Loss(Network& network, const Matrix& x, const Matrix& c) { return network.Forward(x).cwiseProduct(c).sum(); }

void ExpectGradientsMatchFiniteDifferences(NetworkConfig config) {
  Rng rng(7);
  Network network(config, rng);
  network.ResampleNoise(rng);  // fixed noise sample: the function is deterministic
  Matrix x = Matrix::Random(config.inputs, 5);
  Matrix c = Matrix::Random(config.outputs, 5);
  network.ZeroGrad();
  network.Forward(x);
  network.Backward(c);
  int checked = 0;
  for (const Parameter& p : network.Parameters()) {
    for (int i = 0; i < p.value->size(); ++i) {
      double& w = p.value->data()[i];
      const double saved = w, h = 1e-6;
      w = saved + h;
      const double plus = Loss(network, x, c);
      w = saved - h;
      const double minus = Loss(network, x, c);
      w = saved;
      EXPECT_NEAR(p.grad->data()[i], (plus - minus) / (2 * h), 1e-6) << "parameter entry " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Network, PlainGradientsMatchFiniteDifferences) {
  ExpectGradientsMatchFiniteDifferences({6, {8, 7}, 3, false, false, 0.5});
}

TEST(Network, DuelingNoisyGradientsMatchFiniteDifferences) {
  ExpectGradientsMatchFiniteDifferences({6, {8, 7}, 2, true, true, 0.5});
}

TEST(Network, DuelingHeadKeepsMeanAdvantageIdentity) {
  Rng rng(3);
  Network network({5, {16}, 4, true, false, 0.5}, rng);
  const Matrix x = Matrix::Random(5, 20);
  const Matrix q = network.Forward(x);
  const Matrix& v = network.last_value();
  const Matrix& a = network.last_advantage();
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(q.col(i).mean(), v(0, i), 1e-12);  // mean_a Q = V
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(q(k, i) - v(0, i), a(k, i) - a.col(i).mean(), 1e-12);
  }
}

TEST(NoisyLinear, InitialisationAsNoisyNetFactorised) {
  Rng rng(11);
  const int inputs = 25;
  DenseLayer layer(inputs, 10, true, 0.5, rng);
  EXPECT_LE(layer.weight_mu().cwiseAbs().maxCoeff(), 1.0 / std::sqrt(inputs));
  EXPECT_DOUBLE_EQ(layer.weight_sigma().maxCoeff(), 0.5 / 5.0);  // sigma0 / sqrt(p)
  EXPECT_DOUBLE_EQ(layer.weight_sigma().minCoeff(), 0.5 / 5.0);
  EXPECT_DOUBLE_EQ(layer.bias_sigma()(0, 0), 0.1);
}

TEST(NoisyLinear, NoiseIsFactorisedWithKnownStatistics) {
  Rng rng(5);
  DenseLayer layer(20, 20, true, 0.5, rng);
  double sum = 0, sum_squares = 0, f_sum = 0, f_squares = 0;
  long n = 0, nf = 0;
  for (int draw = 0; draw < 500; ++draw) {
    layer.ResampleNoise(rng);
    const Matrix eps = layer.WeightNoise();
    // eps_W = f(eps_out) f(eps_in)^T exactly, with f(x) = sign(x) sqrt|x|.
    ASSERT_NEAR((eps - layer.output_noise() * layer.input_noise().transpose()).cwiseAbs().maxCoeff(), 0.0, 1e-15);
    sum += eps.sum();
    sum_squares += eps.squaredNorm();
    n += eps.size();
    f_sum += layer.input_noise().sum();
    f_squares += layer.input_noise().squaredNorm();
    nf += layer.input_noise().size();
  }
  // For x ~ N(0,1): E f(x) = 0, E f(x)^2 = E|x| = sqrt(2/pi), so Var eps_ij = 2/pi.
  EXPECT_NEAR(f_sum / nf, 0.0, 0.03);
  EXPECT_NEAR(f_squares / nf, std::sqrt(2.0 / M_PI), 0.02);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_squares / n, 2.0 / M_PI, 0.02);
}

TEST(NoisyLinear, EvaluationIsDeterministicAndEqualsTheMean) {
  Rng rng(9);
  Network network({4, {16, 16}, 2, true, true, 0.5}, rng);
  const Matrix x = Matrix::Random(4, 3);
  network.EnableNoise(true);
  network.ResampleNoise(rng);
  const Matrix noisy_a = network.Forward(x);
  network.ResampleNoise(rng);
  const Matrix noisy_b = network.Forward(x);
  EXPECT_GT((noisy_a - noisy_b).cwiseAbs().maxCoeff(), 1e-3);  // noise on: outputs vary
  network.EnableNoise(false);
  const Matrix eval_a = network.Forward(x);
  network.ResampleNoise(rng);
  const Matrix eval_b = network.Forward(x);
  EXPECT_EQ(eval_a, eval_b);  // noise off: bit-identical whatever the noise sample
  // ... and equal to the same network with sigma = 0 and noise on.
  for (DenseLayer& layer : network.layers()) {
    if (!layer.noisy()) continue;
    const std::vector<Parameter> parameters = layer.Parameters();  // mu_W, mu_b, sigma_W, sigma_b
    parameters[2].value->setZero();
    parameters[3].value->setZero();
  }
  network.EnableNoise(true);
  EXPECT_NEAR((network.Forward(x) - eval_a).cwiseAbs().maxCoeff(), 0.0, 1e-12);
}

TEST(Network, JsonRoundTripAndArchitectureMismatchIsAnError) {
  Rng rng(1);
  Network a({4, {8}, 2, true, true, 0.5}, rng), b({4, {8}, 2, true, true, 0.5}, rng);
  b.LoadJson(a.ToJson());
  a.EnableNoise(false);
  b.EnableNoise(false);
  const Matrix x = Matrix::Random(4, 2);
  EXPECT_EQ(a.Forward(x), b.Forward(x));
  Network c({4, {9}, 2, true, true, 0.5}, rng);
  try {
    c.LoadJson(a.ToJson());
    FAIL() << "loaded weights of another architecture";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("architecture"), std::string::npos) << error.what();
  }
}

TEST(Adam, MinimisesAQuadratic) {
  Matrix w = Matrix::Constant(1, 1, 5.0), g = Matrix::Zero(1, 1);
  AdamConfig config;
  config.learning_rate = 0.1;
  Adam adam({{&w, &g}}, config);
  for (int i = 0; i < 500; ++i) {
    g(0, 0) = 2 * (w(0, 0) - 1.5);
    adam.Step();
  }
  EXPECT_NEAR(w(0, 0), 1.5, 1e-3);
}

}  // namespace
}  // namespace ems::learning::rl
