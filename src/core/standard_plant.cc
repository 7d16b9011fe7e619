#include "poise/core/standard_plant.h"

#include "poise/core/error.h"

namespace poise {
namespace {

// Number of leading channels in group `first`, requiring the rest to be in group `second`.
Index split_groups(const std::vector<Channel>& channels, const std::string& first,
                   const std::string& second, const char* what) {
  Index n_first = 0;
  while (n_first < static_cast<Index>(channels.size()) &&
         channels[static_cast<size_t>(n_first)].group == first)
    ++n_first;
  for (size_t i = static_cast<size_t>(n_first); i < channels.size(); ++i) {
    if (channels[i].group != second) {
      throw InvalidArgument(std::string(what) + ": expected the groups '" + first + "' then '" +
                            second + "', got '" + channels[i].group + "' for channel '" +
                            channels[i].name + "'");
    }
  }
  return n_first;
}

}  // namespace

StandardPlant::StandardPlant(StateSpace sys) : sys_(std::move(sys)) {
  nu_ = split_groups(sys_.inputs(), "u", "d", "inputs");
  nd_ = sys_.num_inputs() - nu_;
  ny_ = split_groups(sys_.outputs(), "y", "z", "outputs");
  nz_ = sys_.num_outputs() - ny_;
  POISE_THROW_UNLESS(nu_ > 0, "inputs: a standard plant needs at least one input in group 'u'");
  POISE_THROW_UNLESS(ny_ > 0, "outputs: a standard plant needs at least one output in group 'y'");
}

StandardPlant StandardPlant::from_blocks(const Matrix& A, const Matrix& Bu, const Matrix& Bd,
                                         const Matrix& Cy, const Matrix& Cz, const Matrix& Dyu,
                                         const Matrix& Dyd, const Matrix& Dzu, const Matrix& Dzd,
                                         double ts) {
  const Index n = require_square("A", A);
  const Index nu = Bu.cols(), nd = Bd.cols(), ny = Cy.rows(), nz = Cz.rows();
  require_shape("Bu", Bu, n, nu);
  require_shape("Bd", Bd, n, nd);
  require_shape("Cy", Cy, ny, n);
  require_shape("Cz", Cz, nz, n);
  require_shape("Dyu", Dyu, ny, nu);
  require_shape("Dyd", Dyd, ny, nd);
  require_shape("Dzu", Dzu, nz, nu);
  require_shape("Dzd", Dzd, nz, nd);
  Matrix B(n, nu + nd), C(ny + nz, n), D(ny + nz, nu + nd);
  B << Bu, Bd;
  C << Cy, Cz;
  D << Dyu, Dyd, Dzu, Dzd;
  auto inputs = make_channels("u", nu, "u");
  for (auto& c : make_channels("d", nd, "d")) inputs.push_back(c);
  auto outputs = make_channels("y", ny, "y");
  for (auto& c : make_channels("z", nz, "z")) outputs.push_back(c);
  return StandardPlant(StateSpace(A, B, C, D, ts, inputs, outputs));
}

}  // namespace poise
