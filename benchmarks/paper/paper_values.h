// etsdre/benchmarks/paper/paper_values.h — the numbers the paper prints, read from a data file.
//
// benchmarks/paper/paper_values.yaml holds every number of the paper that `etsdre
// reproduce-paper` compares against (Table III reductions and costs, the Fig. 6 MSEs, the
// Fig. 7 reduction, the printed gamma = 1), each with a comment naming where it is printed.
// LoadPaperValues reads and checks it; nothing else in the pipeline hard-codes a paper number.
//
//   const etsdre::paper::PaperValues v = etsdre::paper::LoadPaperValues(path);
//   const auto* row = v.Table3Row(0.35);  // {sigma 0.35, reduction 76 %, J 38.54}
//
// Bad files (unreadable, a key missing, a wrong type) throw PaperValuesError naming the key.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace etsdre::paper {

/// A paper-values file that cannot be read or lacks a key.
struct PaperValuesError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One row of the paper's Table III.
struct PaperTable3Row {
  double sigma = 0;              ///< trigger parameter of (11)
  double reduction_percent = 0;  ///< printed reduction of transmissions
  double cost = 0;               ///< printed cost J
};

/// Every number of the paper the reproduction compares against.
struct PaperValues {
  std::string source;                  ///< the file it was read from
  double gamma = 0;                    ///< printed attenuation level of (8)
  std::vector<PaperTable3Row> table3;  ///< Table III, in the paper's order
  double fig6_mean_mse = 0;            ///< Fig. 6: mean MSE over the perturbed plants
  double fig6_nominal_mse = 0;         ///< Fig. 6: MSE of the nominal plant
  double fig7_reduction_percent = 0;   ///< Fig. 7: reduction of transmissions

  /// The Table III row printed for `sigma`, or nullptr when the paper prints none.
  const PaperTable3Row* Table3Row(double sigma) const;
};

/// Reads a paper-values file (see benchmarks/paper/paper_values.yaml).
PaperValues LoadPaperValues(const std::filesystem::path& file);

}  // namespace etsdre::paper
