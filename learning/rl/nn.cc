#include "learning/rl/nn.h"

#include <cmath>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

namespace {

Matrix Uniform(int rows, int cols, double bound, Rng& rng) {
  std::uniform_real_distribution<double> uniform(-bound, bound);
  Matrix m(rows, cols);
  for (int c = 0; c < cols; ++c) {
    for (int r = 0; r < rows; ++r) m(r, c) = uniform(rng);
  }
  return m;
}

// f(x) = sign(x) sqrt(|x|) of standard normal samples (factorised NoisyNet noise).
Vector ScaledNoise(int n, Rng& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector v(n);
  for (int i = 0; i < n; ++i) {
    const double x = normal(rng);
    v[i] = (x < 0 ? -1.0 : 1.0) * std::sqrt(std::abs(x));
  }
  return v;
}

}  // namespace

nlohmann::json MatrixToJson(const Matrix& m) {
  nlohmann::json values = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) values.push_back(m(r, c));
  }
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"values", values}};
}

void MatrixFromJson(const nlohmann::json& j, Matrix& m, const std::string& what) {
  if (!j.is_object() || !j.contains("rows") || !j.contains("cols") || !j.contains("values") ||
      j["rows"].get<long>() != m.rows() || j["cols"].get<long>() != m.cols() ||
      static_cast<long>(j["values"].size()) != m.rows() * m.cols()) {
    throw std::invalid_argument(what + ": expected a " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                                " matrix");
  }
  const auto& values = j["values"];
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) m(r, c) = values[r * m.cols() + c].get<double>();
  }
}

DenseLayer::DenseLayer(int inputs, int outputs, bool noisy, double sigma0, Rng& rng)
    : noisy_(noisy), noise_enabled_(noisy) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(inputs));
  weight_mu_ = Uniform(outputs, inputs, bound, rng);
  bias_mu_ = Uniform(outputs, 1, bound, rng);
  const double sigma = noisy ? sigma0 / std::sqrt(static_cast<double>(inputs)) : 0.0;
  weight_sigma_ = Matrix::Constant(outputs, inputs, sigma);
  bias_sigma_ = Matrix::Constant(outputs, 1, sigma);
  noise_in_ = Vector::Zero(inputs);
  noise_out_ = Vector::Zero(outputs);
  ZeroGrad();
  if (noisy) ResampleNoise(rng);
}

void DenseLayer::ResampleNoise(Rng& rng) {
  if (!noisy_) return;
  noise_in_ = ScaledNoise(inputs(), rng);
  noise_out_ = ScaledNoise(outputs(), rng);
}

Matrix DenseLayer::WeightNoise() const { return noise_out_ * noise_in_.transpose(); }

Matrix DenseLayer::EffectiveWeight() const {
  if (!noise_enabled_) return weight_mu_;
  return weight_mu_ + weight_sigma_.cwiseProduct(WeightNoise());
}

Matrix DenseLayer::EffectiveBias() const {
  if (!noise_enabled_) return bias_mu_;
  return bias_mu_ + bias_sigma_.cwiseProduct(Matrix(noise_out_));
}

Matrix DenseLayer::Forward(const Matrix& x) {
  if (x.rows() != inputs()) {
    throw std::invalid_argument("DenseLayer: input has " + std::to_string(x.rows()) + " rows, expected " +
                                std::to_string(inputs()));
  }
  input_ = x;
  if (!noise_enabled_) {  // the evaluation path: no temporaries for the weights
    Matrix y = weight_mu_ * x;
    y.colwise() += bias_mu_.col(0);
    return y;
  }
  Matrix y = EffectiveWeight() * x;
  y.colwise() += EffectiveBias().col(0);
  return y;
}

Matrix DenseLayer::Backward(const Matrix& dy) {
  const Matrix grad_weight = dy * input_.transpose();
  const Matrix grad_bias = dy.rowwise().sum();
  grad_weight_mu_ += grad_weight;
  grad_bias_mu_ += grad_bias;
  if (noise_enabled_) {
    grad_weight_sigma_ += grad_weight.cwiseProduct(WeightNoise());
    grad_bias_sigma_ += grad_bias.cwiseProduct(Matrix(noise_out_));
  }
  if (!noise_enabled_) return weight_mu_.transpose() * dy;
  return EffectiveWeight().transpose() * dy;
}

void DenseLayer::ZeroGrad() {
  grad_weight_mu_ = Matrix::Zero(weight_mu_.rows(), weight_mu_.cols());
  grad_bias_mu_ = Matrix::Zero(bias_mu_.rows(), 1);
  grad_weight_sigma_ = Matrix::Zero(weight_mu_.rows(), weight_mu_.cols());
  grad_bias_sigma_ = Matrix::Zero(bias_mu_.rows(), 1);
}

std::vector<Parameter> DenseLayer::Parameters() {
  std::vector<Parameter> parameters = {{&weight_mu_, &grad_weight_mu_}, {&bias_mu_, &grad_bias_mu_}};
  if (noisy_) {
    parameters.push_back({&weight_sigma_, &grad_weight_sigma_});
    parameters.push_back({&bias_sigma_, &grad_bias_sigma_});
  }
  return parameters;
}

nlohmann::json DenseLayer::ToJson() const {
  nlohmann::json j = {{"inputs", inputs()},
                      {"outputs", outputs()},
                      {"noisy", noisy_},
                      {"weight_mu", MatrixToJson(weight_mu_)},
                      {"bias_mu", MatrixToJson(bias_mu_)}};
  if (noisy_) {
    j["weight_sigma"] = MatrixToJson(weight_sigma_);
    j["bias_sigma"] = MatrixToJson(bias_sigma_);
  }
  return j;
}

void DenseLayer::LoadJson(const nlohmann::json& j) {
  if (j.value("inputs", -1) != inputs() || j.value("outputs", -1) != outputs() || j.value("noisy", !noisy_) != noisy_) {
    throw std::invalid_argument("layer: expected " + std::to_string(inputs()) + " -> " + std::to_string(outputs()) +
                                (noisy_ ? " noisy" : " plain") + ", the file has " + j.dump().substr(0, 80));
  }
  MatrixFromJson(j["weight_mu"], weight_mu_, "weight_mu");
  MatrixFromJson(j["bias_mu"], bias_mu_, "bias_mu");
  if (noisy_) {
    MatrixFromJson(j["weight_sigma"], weight_sigma_, "weight_sigma");
    MatrixFromJson(j["bias_sigma"], bias_sigma_, "bias_sigma");
  }
}

nlohmann::json ToJson(const NetworkConfig& c) { return ConfigToJson(c); }

NetworkConfig NetworkConfigFromJson(const nlohmann::json& j) {
  return ConfigFromJson<NetworkConfig>(j, "network config");
}

Network::Network(const NetworkConfig& config, Rng& rng) : config_(config) {
  if (config.inputs < 1 || config.outputs < 1) throw std::invalid_argument("network: inputs and outputs must be >= 1");
  int width = config.inputs;
  // NoisyNet on every layer that does not read the network's input directly.
  for (size_t i = 0; i < config.hidden.size(); ++i) {
    layers_.emplace_back(width, config.hidden[i], config.noisy && i > 0, config.noisy_sigma0, rng);
    width = config.hidden[i];
  }
  const bool noisy_head = config.noisy && !config.hidden.empty();
  if (config.dueling) {
    layers_.emplace_back(width, 1, noisy_head, config.noisy_sigma0, rng);
    layers_.emplace_back(width, config.outputs, noisy_head, config.noisy_sigma0, rng);
  } else {
    layers_.emplace_back(width, config.outputs, noisy_head, config.noisy_sigma0, rng);
  }
  activations_.resize(config.hidden.size());
}

Matrix Network::Forward(const Matrix& x) {
  const size_t hidden = config_.hidden.size();
  Matrix h = x;
  for (size_t i = 0; i < hidden; ++i) {
    h = layers_[i].Forward(h).cwiseMax(0.0);
    activations_[i] = h;
  }
  if (!config_.dueling) return layers_[hidden].Forward(h);
  last_value_ = layers_[hidden].Forward(h);
  last_advantage_ = layers_[hidden + 1].Forward(h);
  Matrix q = last_advantage_;
  const Eigen::RowVectorXd shift = last_value_.row(0) - last_advantage_.colwise().mean();
  q.rowwise() += shift;
  return q;
}

void Network::Backward(const Matrix& d_output) {
  const size_t hidden = config_.hidden.size();
  Matrix dh;
  if (config_.dueling) {
    // Q_a = V + A_a - mean(A): dV = sum_a dQ_a, dA_a = dQ_a - mean_a(dQ).
    const Matrix d_value = d_output.colwise().sum();
    Matrix d_advantage = d_output;
    d_advantage.rowwise() -= d_output.colwise().mean();
    dh = layers_[hidden].Backward(d_value) + layers_[hidden + 1].Backward(d_advantage);
  } else {
    dh = layers_[hidden].Backward(d_output);
  }
  for (size_t i = hidden; i-- > 0;) {
    const Matrix dz = dh.cwiseProduct((activations_[i].array() > 0.0).cast<double>().matrix());
    dh = layers_[i].Backward(dz);
  }
}

void Network::ResampleNoise(Rng& rng) {
  for (DenseLayer& layer : layers_) layer.ResampleNoise(rng);
}

void Network::EnableNoise(bool enabled) {
  for (DenseLayer& layer : layers_) layer.EnableNoise(enabled);
}

void Network::ZeroGrad() {
  for (DenseLayer& layer : layers_) layer.ZeroGrad();
}

std::vector<Parameter> Network::Parameters() {
  std::vector<Parameter> all;
  for (DenseLayer& layer : layers_) {
    for (const Parameter& p : layer.Parameters()) all.push_back(p);
  }
  return all;
}

void Network::CopyWeightsFrom(const Network& other) { PolyakUpdateFrom(other, 1.0); }

void Network::PolyakUpdateFrom(const Network& other, double rate) {
  auto& source = const_cast<Network&>(other);  // Parameters() is non-const; values are only read
  std::vector<Parameter> to = Parameters(), from = source.Parameters();
  if (to.size() != from.size()) throw std::logic_error("PolyakUpdateFrom: different architectures");
  for (size_t i = 0; i < to.size(); ++i) *to[i].value = (1.0 - rate) * *to[i].value + rate * *from[i].value;
}

nlohmann::json Network::ToJson() const {
  nlohmann::json layers = nlohmann::json::array();
  for (const DenseLayer& layer : layers_) layers.push_back(layer.ToJson());
  return {{"config", rl::ToJson(config_)}, {"layers", layers}};
}

void Network::LoadJson(const nlohmann::json& j) {
  if (!j.contains("config") || !j.contains("layers")) throw std::invalid_argument("network: no config/layers");
  if (rl::ToJson(NetworkConfigFromJson(j["config"])) != rl::ToJson(config_)) {
    throw std::invalid_argument("network: the file's architecture " + j["config"].dump() + " is not the expected " +
                                rl::ToJson(config_).dump());
  }
  if (j["layers"].size() != layers_.size()) throw std::invalid_argument("network: wrong number of layers");
  for (size_t i = 0; i < layers_.size(); ++i) layers_[i].LoadJson(j["layers"][i]);
}

Adam::Adam(std::vector<Parameter> parameters, AdamConfig config) : parameters_(std::move(parameters)), config_(config) {
  for (const Parameter& p : parameters_) {
    first_.push_back(Matrix::Zero(p.value->rows(), p.value->cols()));
    second_.push_back(Matrix::Zero(p.value->rows(), p.value->cols()));
  }
}

void Adam::Step() {
  double scale = 1.0;
  if (config_.max_grad_norm > 0) {
    double squared = 0.0;
    for (const Parameter& p : parameters_) squared += p.grad->squaredNorm();
    const double norm = std::sqrt(squared);
    if (norm > config_.max_grad_norm) scale = config_.max_grad_norm / norm;
  }
  ++steps_;
  const double correction1 = 1.0 - std::pow(config_.beta1, static_cast<double>(steps_));
  const double correction2 = 1.0 - std::pow(config_.beta2, static_cast<double>(steps_));
  for (size_t i = 0; i < parameters_.size(); ++i) {
    const Matrix g = *parameters_[i].grad * scale;
    first_[i] = config_.beta1 * first_[i] + (1.0 - config_.beta1) * g;
    second_[i] = config_.beta2 * second_[i] + (1.0 - config_.beta2) * g.cwiseProduct(g);
    const Matrix denominator = ((second_[i] / correction2).cwiseSqrt().array() + config_.epsilon).matrix();
    *parameters_[i].value -= config_.learning_rate * (first_[i] / correction1).cwiseQuotient(denominator);
  }
}

nlohmann::json Adam::ToJson() const {
  nlohmann::json first = nlohmann::json::array(), second = nlohmann::json::array();
  for (size_t i = 0; i < first_.size(); ++i) {
    first.push_back(MatrixToJson(first_[i]));
    second.push_back(MatrixToJson(second_[i]));
  }
  return {{"steps", steps_}, {"first", first}, {"second", second}};
}

void Adam::LoadJson(const nlohmann::json& j) {
  if (j["first"].size() != first_.size() || j["second"].size() != second_.size()) {
    throw std::invalid_argument("optimiser state: wrong number of tensors");
  }
  steps_ = j["steps"].get<long long>();
  for (size_t i = 0; i < first_.size(); ++i) {
    MatrixFromJson(j["first"][i], first_[i], "adam first moment");
    MatrixFromJson(j["second"][i], second_[i], "adam second moment");
  }
}

Matrix LogSoftmax(const Matrix& logits) {
  Matrix out = logits;
  for (int c = 0; c < logits.cols(); ++c) {
    const double top = logits.col(c).maxCoeff();
    const double log_sum = top + std::log((logits.col(c).array() - top).exp().sum());
    out.col(c).array() -= log_sum;
  }
  return out;
}

Matrix Softmax(const Matrix& logits) { return LogSoftmax(logits).array().exp().matrix(); }

}  // namespace ems::learning::rl
