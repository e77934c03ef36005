#include "planner_args.hpp"

#include <cstdlib>
#include <filesystem>

namespace aimppi::cli {

namespace fs = std::filesystem;

const std::vector<std::string>& planner_option_names() {
  static const std::vector<std::string> names = {"method",
                                                 "model",
                                                 "samples",
                                                 "clusters",
                                                 "rollouts",
                                                 "threads",
                                                 "budget-ms",
                                                 "risk-exact",
                                                 "fp32",
                                                 "w-soft",
                                                 "w-hard",
                                                 "risk-threshold",
                                                 "sigma",
                                                 "ood-sigma-scale",
                                                 "no-range-check",
                                                 "no-ood-worst-case",
                                                 "ood-stop-fraction",
                                                 "risk-mc"};
  return names;
}

std::string default_model_path() {
  if (const char* env = std::getenv("AIMPPI_MODEL"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path() / ".." / "share" / "aimppi" / "models" / "garpm.safetensors";
    if (fs::exists(installed)) return installed.lexically_normal().string();
  }
  return (fs::path(AIMPPI_SOURCE_DIR) / "models" / "garpm.safetensors").string();
}

PlannerOptions planner_options(const Args& args, const std::string& default_method) {
  PlannerOptions opt;
  const std::string method = args.get_string("method", default_method);
  if (!parse_method(method, &opt.method)) {
    throw UsageError{"--method = '" + method + "': must be tracking, ours, b1, b2, b3 or b4"};
  }
  opt.prediction.model_path = args.get_string("model", default_model_path());
  opt.mppi.samples = static_cast<int>(args.get_int("samples", opt.mppi.samples, 1, 65536));
  opt.prediction.clusters =
      static_cast<int>(args.get_int("clusters", opt.prediction.clusters, 1, 64));
  opt.prediction.rollouts =
      static_cast<int>(args.get_int("rollouts", opt.prediction.rollouts, 1, 256));
  opt.execution.threads = static_cast<int>(args.get_int("threads", 0, 0, 1024));
  opt.budget.cycle_ms = args.get_double("budget-ms", 0.0, 0.0, 10000.0);
  // The 20-node quadrature per mixture component instead of the table.
  if (args.flag("risk-exact")) opt.risk.tabulated = false;
  // Agent positions drawn from the mixtures instead of the exact disk
  // probability (the checked alternative, for the evaluation's ablation).
  if (args.flag("risk-mc")) opt.risk.estimator = RiskEstimator::kMonteCarlo;
  // The risk cost (paper eq. 13) and the mixture components' spread.
  opt.risk.w_soft = args.get_double("w-soft", opt.risk.w_soft, 0.0, 1e9);
  opt.risk.w_hard = args.get_double("w-hard", opt.risk.w_hard, 0.0, 1e9);
  opt.risk.threshold = args.get_double("risk-threshold", opt.risk.threshold, 1e-6, 1.0 - 1e-6);
  opt.risk.sigma = args.get_double("sigma", opt.risk.sigma, 0.011, 20.0);
  // Outside the model's training ranges (docs/planner.md): the widening of
  // the flagged agents' mixtures, or no check at all.
  opt.risk.ood_sigma_scale =
      args.get_double("ood-sigma-scale", opt.risk.ood_sigma_scale, 1.0, 20.0);
  if (args.flag("no-range-check")) opt.prediction.check_ranges = false;
  if (args.flag("no-ood-worst-case")) opt.risk.ood_worst_case = false;
  opt.mppi.ood_stop_fraction =
      args.get_double("ood-stop-fraction", opt.mppi.ood_stop_fraction, 0.0, 0.5);
  // float32 predictor products even where bf16 ones would run.
  if (args.flag("fp32")) opt.prediction.precision = Precision::kFloat32;
  return opt;
}

}  // namespace aimppi::cli
