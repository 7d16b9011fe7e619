#include "poise/core/state_space.h"

#include <cmath>

#include "poise/core/error.h"

namespace poise {

std::vector<Channel> make_channels(const std::string& prefix, Index n, const std::string& group) {
  std::vector<Channel> channels;
  channels.reserve(static_cast<size_t>(n));
  for (Index i = 0; i < n; ++i) channels.push_back({prefix + std::to_string(i + 1), group});
  return channels;
}

StateSpace::StateSpace() : StateSpace(Matrix(0, 0), Matrix(0, 0), Matrix(0, 0), Matrix(0, 0)) {}

StateSpace::StateSpace(Matrix A, Matrix B, Matrix C, Matrix D, double ts,
                       std::vector<Channel> inputs, std::vector<Channel> outputs)
    : A_(std::move(A)), B_(std::move(B)), C_(std::move(C)), D_(std::move(D)), ts_(ts) {
  const Index n = require_square("A", A_);
  // An empty B or C with states is allowed to mean "no inputs/outputs" when given as 0×0.
  if (B_.size() == 0 && B_.rows() != n) B_.resize(n, D_.cols());
  if (C_.size() == 0 && C_.cols() != n) C_.resize(D_.rows(), n);
  require_shape("B", B_, n, -1);
  require_shape("C", C_, -1, n);
  require_shape("D", D_, C_.rows(), B_.cols());
  require_finite("A", A_);
  require_finite("B", B_);
  require_finite("C", C_);
  require_finite("D", D_);
  POISE_THROW_UNLESS(
      std::isfinite(ts_) && ts_ >= 0.0,
      "ts: expected 0 (continuous) or a positive sample time, got " + std::to_string(ts_));
  inputs_ = inputs.empty() ? make_channels("u", B_.cols()) : std::move(inputs);
  outputs_ = outputs.empty() ? make_channels("y", C_.rows()) : std::move(outputs);
  POISE_THROW_UNLESS(static_cast<Index>(inputs_.size()) == B_.cols(),
                     "inputs: expected " + std::to_string(B_.cols()) + " channels, got " +
                         std::to_string(inputs_.size()));
  POISE_THROW_UNLESS(static_cast<Index>(outputs_.size()) == C_.rows(),
                     "outputs: expected " + std::to_string(C_.rows()) + " channels, got " +
                         std::to_string(outputs_.size()));
}

StateSpace StateSpace::gain(const Matrix& D, double ts) {
  return StateSpace(Matrix(0, 0), Matrix(0, D.cols()), Matrix(D.rows(), 0), D, ts);
}

namespace {
std::vector<Index> indices_of(const std::vector<Channel>& channels, const std::string& group) {
  std::vector<Index> idx;
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i].group == group) idx.push_back(static_cast<Index>(i));
  return idx;
}
Index index_of(const std::vector<Channel>& channels, const std::string& name, const char* what) {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i].name == name) return static_cast<Index>(i);
  throw InvalidArgument(std::string(what) + ": no channel named '" + name + "'");
}
}  // namespace

std::vector<Index> StateSpace::input_indices(const std::string& group) const {
  return indices_of(inputs_, group);
}
std::vector<Index> StateSpace::output_indices(const std::string& group) const {
  return indices_of(outputs_, group);
}
Index StateSpace::input_index(const std::string& name) const {
  return index_of(inputs_, name, "inputs");
}
Index StateSpace::output_index(const std::string& name) const {
  return index_of(outputs_, name, "outputs");
}

StateSpace StateSpace::subsystem(const std::vector<Index>& in,
                                 const std::vector<Index>& out) const {
  const Index n = num_states();
  Matrix B(n, static_cast<Index>(in.size())), C(static_cast<Index>(out.size()), n);
  Matrix D(static_cast<Index>(out.size()), static_cast<Index>(in.size()));
  std::vector<Channel> ins, outs;
  for (size_t j = 0; j < in.size(); ++j) {
    POISE_THROW_UNLESS(in[j] >= 0 && in[j] < num_inputs(),
                       "in: input index " + std::to_string(in[j]) + " out of range [0, " +
                           std::to_string(num_inputs()) + ")");
    B.col(static_cast<Index>(j)) = B_.col(in[j]);
    ins.push_back(inputs_[static_cast<size_t>(in[j])]);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    POISE_THROW_UNLESS(out[i] >= 0 && out[i] < num_outputs(),
                       "out: output index " + std::to_string(out[i]) + " out of range [0, " +
                           std::to_string(num_outputs()) + ")");
    C.row(static_cast<Index>(i)) = C_.row(out[i]);
    outs.push_back(outputs_[static_cast<size_t>(out[i])]);
  }
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t j = 0; j < in.size(); ++j)
      D(static_cast<Index>(i), static_cast<Index>(j)) = D_(out[i], in[j]);
  return StateSpace(A_, B, C, D, ts_, ins, outs);
}

StateSpace StateSpace::select(const std::string& in_group, const std::string& out_group) const {
  return subsystem(input_indices(in_group), output_indices(out_group));
}

StateSpace StateSpace::with_inputs(std::vector<Channel> inputs) const {
  return StateSpace(A_, B_, C_, D_, ts_, std::move(inputs), outputs_);
}
StateSpace StateSpace::with_outputs(std::vector<Channel> outputs) const {
  return StateSpace(A_, B_, C_, D_, ts_, inputs_, std::move(outputs));
}

StateSpace StateSpace::transformed(const Matrix& T) const {
  require_shape("T", T, num_states(), num_states());
  Eigen::PartialPivLU<Matrix> lu(T);
  POISE_THROW_UNLESS(std::abs(lu.determinant()) > 0.0, "T: expected an invertible matrix");
  return StateSpace(lu.solve(A_ * T), lu.solve(B_), C_ * T, D_, ts_, inputs_, outputs_);
}

void require_same_domain(const StateSpace& a, const StateSpace& b, const std::string& what) {
  if (a.ts() != b.ts()) {
    throw InvalidArgument(what + ": expected systems with the same sample time, got " +
                          std::to_string(a.ts()) + " s and " + std::to_string(b.ts()) + " s");
  }
}

}  // namespace poise
