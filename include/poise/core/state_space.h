/// @file
/// Linear time-invariant systems in state-space form with named, grouped channels.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "poise/core/types.h"

namespace poise {

/// One input or output channel: a name ("u1", "y3", "z") and a group ("u", "d", "y", "z").
/// Groups let a standard plant tell actuator inputs u from disturbance inputs d and sensor
/// outputs y from performance outputs z.
struct Channel {
  std::string name;   ///< channel name, e.g. "u1", "y3", "z"
  std::string group;  ///< channel group, e.g. "u", "d", "y", "z"; empty: none
  /// Equal when both name and group are equal.
  bool operator==(const Channel&) const = default;
};

/// n default channels named prefix1..prefixN in group @p group (empty group: none).
std::vector<Channel> make_channels(const std::string& prefix, Index n,
                                   const std::string& group = "");

/// A linear time-invariant system
///
///     continuous (ts = 0):  x' = A x + B u,        y = C x + D u
///     discrete   (ts > 0):  x(k+1) = A x(k) + B u(k),  y(k) = C x(k) + D u(k)
///
/// with A n×n, B n×m, C p×n, D p×m, and m input and p output channels that carry names and
/// groups. Immutable after construction except through the with_* helpers that return copies.
class StateSpace {
 public:
  /// The empty continuous system (no states, inputs or outputs).
  StateSpace();
  /// Checks shapes and finiteness; throws InvalidArgument naming the offending matrix.
  /// @p ts is the sample time in seconds: 0 for continuous time, > 0 for discrete time.
  /// Channels default to u1..um and y1..yp without groups.
  StateSpace(Matrix A, Matrix B, Matrix C, Matrix D, double ts = 0.0,
             std::vector<Channel> inputs = {}, std::vector<Channel> outputs = {});
  /// A static gain y = D u (no states).
  static StateSpace gain(const Matrix& D, double ts = 0.0);

  /// State matrix A (n×n).
  const Matrix& A() const { return A_; }
  /// Input matrix B (n×m).
  const Matrix& B() const { return B_; }
  /// Output matrix C (p×n).
  const Matrix& C() const { return C_; }
  /// Feedthrough matrix D (p×m).
  const Matrix& D() const { return D_; }
  /// Sample time in seconds; 0 for a continuous-time system.
  double ts() const { return ts_; }
  /// True for a discrete-time system (ts > 0).
  bool is_discrete() const { return ts_ > 0.0; }
  /// Number of states n.
  Index num_states() const { return A_.rows(); }
  /// Number of inputs m.
  Index num_inputs() const { return B_.cols(); }
  /// Number of outputs p.
  Index num_outputs() const { return C_.rows(); }

  /// The m input channels, in order.
  const std::vector<Channel>& inputs() const { return inputs_; }
  /// The p output channels, in order.
  const std::vector<Channel>& outputs() const { return outputs_; }
  /// Indices of the inputs in @p group, in order (possibly empty).
  std::vector<Index> input_indices(const std::string& group) const;
  /// Indices of the outputs in @p group, in order (possibly empty).
  std::vector<Index> output_indices(const std::string& group) const;
  /// Index of the input named @p name; throws InvalidArgument when there is none.
  Index input_index(const std::string& name) const;
  /// Index of the output named @p name; throws InvalidArgument when there is none.
  Index output_index(const std::string& name) const;

  /// The subsystem from the inputs @p in to the outputs @p out (indices into this system).
  StateSpace subsystem(const std::vector<Index>& in, const std::vector<Index>& out) const;
  /// The subsystem from the inputs of group @p in_group to the outputs of group @p out_group.
  StateSpace select(const std::string& in_group, const std::string& out_group) const;

  /// A copy with new input channel labels: m of them (else throws InvalidArgument), or none
  /// for the defaults u1..um.
  StateSpace with_inputs(std::vector<Channel> inputs) const;
  /// A copy with new output channel labels: p of them (else throws InvalidArgument), or none
  /// for the defaults y1..yp.
  StateSpace with_outputs(std::vector<Channel> outputs) const;
  /// A copy in new state coordinates x = T x_new: (T⁻¹AT, T⁻¹B, CT, D).
  StateSpace transformed(const Matrix& T) const;

 private:
  Matrix A_, B_, C_, D_;
  double ts_ = 0.0;
  std::vector<Channel> inputs_, outputs_;
};

/// The sample-time check shared by interconnections: both continuous, or equal sample times.
void require_same_domain(const StateSpace& a, const StateSpace& b, const std::string& what);

}  // namespace poise
