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

  const StateSpace& system() const { return sys_; }
  Index nx() const { return sys_.num_states(); }
  Index nu() const { return nu_; }
  Index nd() const { return nd_; }
  Index ny() const { return ny_; }
  Index nz() const { return nz_; }

  const Matrix& A() const { return sys_.A(); }
  auto Bu() const { return sys_.B().leftCols(nu_); }
  auto Bd() const { return sys_.B().rightCols(nd_); }
  auto Cy() const { return sys_.C().topRows(ny_); }
  auto Cz() const { return sys_.C().bottomRows(nz_); }
  auto Dyu() const { return sys_.D().topLeftCorner(ny_, nu_); }
  auto Dyd() const { return sys_.D().topRightCorner(ny_, nd_); }
  auto Dzu() const { return sys_.D().bottomLeftCorner(nz_, nu_); }
  auto Dzd() const { return sys_.D().bottomRightCorner(nz_, nd_); }

 private:
  StateSpace sys_;
  Index nu_ = 0, nd_ = 0, ny_ = 0, nz_ = 0;
};

}  // namespace poise
