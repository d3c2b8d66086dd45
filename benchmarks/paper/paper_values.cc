#include "paper_values.h"

#include <yaml-cpp/yaml.h>

namespace etsdre::paper {
namespace {

double Get(const YAML::Node& node, const std::string& key, const std::string& where) {
  const YAML::Node v = node[key];
  if (!v) throw PaperValuesError(where + ": missing key '" + key + "'");
  try {
    return v.as<double>();
  } catch (const YAML::Exception&) {
    throw PaperValuesError(where + ": '" + key + "' is not a number");
  }
}

YAML::Node Section(const YAML::Node& root, const std::string& key, const std::string& where) {
  const YAML::Node v = root[key];
  if (!v) throw PaperValuesError(where + ": missing key '" + key + "'");
  return v;
}

}  // namespace

const PaperTable3Row* PaperValues::Table3Row(double sigma) const {
  for (const PaperTable3Row& r : table3)
    if (r.sigma == sigma) return &r;
  return nullptr;
}

PaperValues LoadPaperValues(const std::filesystem::path& file) {
  PaperValues v;
  v.source = file.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(v.source);
  } catch (const YAML::Exception& e) {
    throw PaperValuesError(v.source + ": " + e.what());
  }
  v.gamma = Get(root, "gamma", v.source);
  const YAML::Node table = Section(root, "table3", v.source);
  if (!table.IsSequence()) throw PaperValuesError(v.source + ": 'table3' is not a list");
  for (size_t i = 0; i < table.size(); ++i) {
    const std::string where = v.source + ": table3[" + std::to_string(i) + "]";
    v.table3.push_back({Get(table[i], "sigma", where), Get(table[i], "reduction_percent", where),
                        Get(table[i], "cost", where)});
  }
  const YAML::Node fig6 = Section(root, "fig6", v.source);
  v.fig6_mean_mse = Get(fig6, "mean_mse", v.source + ": fig6");
  v.fig6_nominal_mse = Get(fig6, "nominal_mse", v.source + ": fig6");
  v.fig7_reduction_percent =
      Get(Section(root, "fig7", v.source), "reduction_percent", v.source + ": fig7");
  return v;
}

}  // namespace etsdre::paper
