/// @file
/// The standard plant P̃ of eq. (10) of [1]: inputs [u; d], outputs [y; z].
///
/// [1] Inferential disturbance-observer paper restated in docs/method.md (§2).
#pragma once

#include "poise/core/state_space.h"

namespace poise {

/// A StateSpace whose inputs are the actuator inputs u (group "u") followed by the disturbance
/// inputs d (group "d"), and whose outputs are the sensor outputs y (group "y") followed by the
/// performance outputs z (group "z"):
///
///     x' = Ã x + B̃u u + B̃d d,   y = C̃y x + D̃yu u + D̃yd d,   z = C̃z x + D̃zu u + D̃zd d.
class StandardPlant {
 public:
  StandardPlant() = default;
  /// Takes a system whose channels carry the groups u, d, y, z in that order (u and y
  /// required, d and z may be empty); throws InvalidArgument otherwise.
  explicit StandardPlant(StateSpace sys);
  /// Builds the labelled system from blocks: B = [Bu Bd], C = [Cy; Cz], D = [Dyu Dyd; Dzu Dzd].
  /// Channels are named u1.., d1.., y1.., z1.. unless given.
  static StandardPlant from_blocks(const Matrix& A, const Matrix& Bu, const Matrix& Bd,
                                   const Matrix& Cy, const Matrix& Cz, const Matrix& Dyu,
                                   const Matrix& Dyd, const Matrix& Dzu, const Matrix& Dzd,
                                   double ts = 0.0);

  /// The labelled system: inputs [u; d], outputs [y; z].
  const StateSpace& system() const { return sys_; }
  /// Number of states nx.
  Index nx() const { return sys_.num_states(); }
  /// Number of actuator inputs u.
  Index nu() const { return nu_; }
  /// Number of disturbance inputs d.
  Index nd() const { return nd_; }
  /// Number of sensor outputs y.
  Index ny() const { return ny_; }
  /// Number of performance outputs z.
  Index nz() const { return nz_; }

  /// Ã (nx×nx).
  const Matrix& A() const { return sys_.A(); }
  /// B̃u (nx×nu), a block view of system().B().
  auto Bu() const { return sys_.B().leftCols(nu_); }
  /// B̃d (nx×nd), a block view of system().B().
  auto Bd() const { return sys_.B().rightCols(nd_); }
  /// C̃y (ny×nx), a block view of system().C().
  auto Cy() const { return sys_.C().topRows(ny_); }
  /// C̃z (nz×nx), a block view of system().C().
  auto Cz() const { return sys_.C().bottomRows(nz_); }
  /// D̃yu (ny×nu), a block view of system().D().
  auto Dyu() const { return sys_.D().topLeftCorner(ny_, nu_); }
  /// D̃yd (ny×nd), a block view of system().D().
  auto Dyd() const { return sys_.D().topRightCorner(ny_, nd_); }
  /// D̃zu (nz×nu), a block view of system().D().
  auto Dzu() const { return sys_.D().bottomLeftCorner(nz_, nu_); }
  /// D̃zd (nz×nd), a block view of system().D().
  auto Dzd() const { return sys_.D().bottomRightCorner(nz_, nd_); }

 private:
  StateSpace sys_;
  Index nu_ = 0, nd_ = 0, ny_ = 0, nz_ = 0;
};

}  // namespace poise
