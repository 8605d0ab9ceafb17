#pragma once

// Small dense networks for the switcher, in Eigen with hand-written backpropagation
// (verified against finite differences in tests/learning/rl_nn_test.cc). A batch is a
// matrix with one sample per column. Decisions take a few microseconds, and no file
// here includes LibTorch.

#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace ems::learning::rl {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using Rng = std::mt19937_64;

// A trainable tensor and its gradient (biases are n x 1 matrices).
struct Parameter {
  Matrix* value;
  Matrix* grad;
};

// y = W x + b. With `noisy` a factorised-Gaussian NoisyNet layer (Fortunato et al.):
// W = mu_W + sigma_W (.) eps_W, eps_W = f(eps_out) f(eps_in)^T, f(x) = sign(x) sqrt|x|,
// mu ~ U(+-1/sqrt(in)), sigma = sigma0 / sqrt(in). Noise is used only while
// noise_enabled(); otherwise the layer is its mean (evaluation). A plain layer's
// weights start as U(+-1/sqrt(in)).
class DenseLayer {
 public:
  DenseLayer(int inputs, int outputs, bool noisy, double sigma0, Rng& rng);

  // Caches `x` (inputs x B) for Backward.
  Matrix Forward(const Matrix& x);
  // Accumulates parameter gradients for dy (outputs x B) of the last Forward; returns dx.
  Matrix Backward(const Matrix& dy);

  void ResampleNoise(Rng& rng);  // new eps_in, eps_out (no-op for a plain layer)
  void EnableNoise(bool enabled) { noise_enabled_ = enabled && noisy_; }
  bool noise_enabled() const { return noise_enabled_; }
  bool noisy() const { return noisy_; }
  int inputs() const { return static_cast<int>(weight_mu_.cols()); }
  int outputs() const { return static_cast<int>(weight_mu_.rows()); }

  Matrix EffectiveWeight() const;  // what Forward multiplies by now
  Matrix EffectiveBias() const;
  Matrix WeightNoise() const;                                // eps_W = f(eps_out) f(eps_in)^T
  const Vector& input_noise() const { return noise_in_; }    // f(eps_in)
  const Vector& output_noise() const { return noise_out_; }  // f(eps_out)
  const Matrix& weight_mu() const { return weight_mu_; }
  const Matrix& weight_sigma() const { return weight_sigma_; }
  const Matrix& bias_sigma() const { return bias_sigma_; }

  void ZeroGrad();
  std::vector<Parameter> Parameters();
  nlohmann::json ToJson() const;
  // Throws std::invalid_argument if `j` does not hold a layer of this shape and type.
  void LoadJson(const nlohmann::json& j);

 private:
  bool noisy_;
  bool noise_enabled_;
  Matrix weight_mu_, bias_mu_, weight_sigma_, bias_sigma_;
  Matrix grad_weight_mu_, grad_bias_mu_, grad_weight_sigma_, grad_bias_sigma_;
  Vector noise_in_, noise_out_;  // f(eps_in), f(eps_out)
  Matrix input_;
};

struct NetworkConfig {
  int inputs = 28;                     // state dimension
  std::vector<int> hidden = {64, 64};  // ReLU layers
  int outputs = 2;                     // one per action (1 for a value network)
  bool dueling = false;                // Q = V + A - mean(A) from two heads on the last hidden layer
  bool noisy = false;                  // every layer after the first is a NoisyNet layer
  double noisy_sigma0 = 0.5;           // NoisyNet sigma0 (sigma = sigma0 / sqrt(fan-in))

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("inputs", &inputs);
    archive->Visit("hidden", &hidden);
    archive->Visit("outputs", &outputs);
    archive->Visit("dueling", &dueling);
    archive->Visit("noisy", &noisy);
    archive->Visit("noisy_sigma0", &noisy_sigma0);
  }
};
nlohmann::json ToJson(const NetworkConfig& config);
NetworkConfig NetworkConfigFromJson(const nlohmann::json& j);

// An MLP with ReLU hidden layers and a linear (optionally dueling) head. Not copyable
// (optimisers hold pointers into it); use CopyWeightsFrom for a target network.
class Network {
 public:
  Network(const NetworkConfig& config, Rng& rng);
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  Matrix Forward(const Matrix& x);        // outputs x B
  void Backward(const Matrix& d_output);  // for the last Forward
  // Dueling heads of the last Forward: V (1 x B) and A (outputs x B).
  const Matrix& last_value() const { return last_value_; }
  const Matrix& last_advantage() const { return last_advantage_; }

  void ResampleNoise(Rng& rng);
  void EnableNoise(bool enabled);
  void ZeroGrad();
  std::vector<Parameter> Parameters();
  void CopyWeightsFrom(const Network& other);
  void PolyakUpdateFrom(const Network& other, double rate);  // this = (1 - rate) this + rate other

  const NetworkConfig& config() const { return config_; }
  std::vector<DenseLayer>& layers() { return layers_; }
  nlohmann::json ToJson() const;  // config + every layer
  // Throws std::invalid_argument naming the mismatch if `j` is not this architecture.
  void LoadJson(const nlohmann::json& j);

 private:
  NetworkConfig config_;
  std::vector<DenseLayer> layers_;   // hidden..., then head (or value head, advantage head)
  std::vector<Matrix> activations_;  // ReLU outputs of the hidden layers
  Matrix last_value_, last_advantage_;
};

struct AdamConfig {
  double learning_rate = 2.5e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  double max_grad_norm = 10.0;  // global gradient-norm clip; <= 0 disables
};

class Adam {
 public:
  Adam(std::vector<Parameter> parameters, AdamConfig config);
  void Step();  // uses and then keeps the gradients (call ZeroGrad on the network)
  nlohmann::json ToJson() const;
  void LoadJson(const nlohmann::json& j);
  long long steps() const { return steps_; }

 private:
  std::vector<Parameter> parameters_;
  AdamConfig config_;
  std::vector<Matrix> first_, second_;
  long long steps_ = 0;
};

// Column-wise softmax and log-softmax of logits (actions x B).
Matrix Softmax(const Matrix& logits);
Matrix LogSoftmax(const Matrix& logits);

// Matrix <-> JSON (row-major list of numbers); FromJson throws std::invalid_argument on a size mismatch.
nlohmann::json MatrixToJson(const Matrix& m);
void MatrixFromJson(const nlohmann::json& j, Matrix& m, const std::string& what);

}  // namespace ems::learning::rl
