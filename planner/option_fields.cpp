// The option table (aimppi/option_fields.hpp): every bound, unit and flag of
// the planner's options, written here once.
#include "aimppi/option_fields.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace aimppi {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const char* const kPrecisions[] = {"float32", "bf16"};
const char* const kEstimators[] = {"analytic", "monte_carlo"};

const OptionSwitch kRiskExact[] = {{"risk-exact", "false"}};
const OptionSwitch kRiskMc[] = {{"risk-mc", "monte_carlo"}};
const OptionSwitch kPrecisionSwitches[] = {{"fp32", "float32"}, {"bf16", "bf16"}};
const OptionSwitch kNoRangeCheck[] = {{"no-range-check", "false"}};
const OptionSwitch kNoWorstCase[] = {{"no-ood-worst-case", "false"}};

template <typename T>
std::span<const char* const> choices_of() {
  if constexpr (std::is_same_v<T, Method>) return method_names();
  if constexpr (std::is_same_v<T, Precision>) return kPrecisions;
  if constexpr (std::is_same_v<T, RiskEstimator>) return kEstimators;
  return {};
}

template <typename T>
constexpr FieldType type_of() {
  if constexpr (std::is_same_v<T, bool>) return FieldType::kBool;
  if constexpr (std::is_same_v<T, int>) return FieldType::kInt;
  if constexpr (std::is_same_v<T, std::uint64_t>) return FieldType::kUint64;
  if constexpr (std::is_same_v<T, double>) return FieldType::kDouble;
  if constexpr (std::is_same_v<T, std::string>) return FieldType::kText;
  return FieldType::kChoice;
}

template <typename T>
OptionValue to_value(const T& v) {
  if constexpr (std::is_same_v<T, int>) {
    return static_cast<std::int64_t>(v);
  } else if constexpr (std::is_enum_v<T>) {
    const auto names = choices_of<T>();
    const auto i = static_cast<std::size_t>(v);
    // An out-of-range enum value (a cast) reads as a name check_option refuses.
    if (i < names.size()) return std::string(names[i]);
    std::string bad("#");
    bad.append(std::to_string(i));
    return bad;
  } else {
    return v;
  }
}

// `v` has passed check_option() for this field.
template <typename T>
void from_value(const OptionValue& v, T& out) {
  if constexpr (std::is_same_v<T, int>) {
    out = static_cast<int>(std::get<std::int64_t>(v));
  } else if constexpr (std::is_enum_v<T>) {
    const auto names = choices_of<T>();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (std::get<std::string>(v) == names[i]) out = static_cast<T>(i);
    }
  } else {
    out = std::get<T>(v);
  }
}

template <auto Group, auto Member>
OptionValue get_member(const PlannerOptions& o) {
  return to_value((o.*Group).*Member);
}
template <auto Group, auto Member>
void set_member(PlannerOptions& o, const OptionValue& v) {
  from_value(v, (o.*Group).*Member);
}
template <auto Member>
OptionValue get_top(const PlannerOptions& o) {
  return to_value(o.*Member);
}
template <auto Member>
void set_top(PlannerOptions& o, const OptionValue& v) {
  from_value(v, o.*Member);
}

// A row under construction: the type, choices and accessors come from the
// member; the rest is said by the chained calls.
struct Row : OptionField {
  Row& range(double lo, double hi) {
    min = lo;
    max = hi;
    return *this;
  }
  Row& open(bool lo, bool hi) {
    min_open = lo;
    max_open = hi;
    return *this;
  }
  Row& in(const char* u) {
    unit = u;
    return *this;
  }
  Row& says(const char* h) {
    help = h;
    return *this;
  }
  Row& cli(const char* f) {
    flag = f;
    return *this;
  }
  Row& toggles(std::span<const OptionSwitch> s) {
    switches = s;
    return *this;
  }
};

template <typename T>
Row blank(const char* group, const char* member) {
  Row r{};
  r.group = group;
  r.member = member;
  r.type = type_of<T>();
  r.min = -kInf;
  r.max = kInf;
  r.unit = "";
  r.help = "";
  r.choices = choices_of<T>();
  return r;
}

template <auto Group, auto Member, typename S, typename T>
Row member_row(const char* group, const char* member, T S::*) {
  Row r = blank<T>(group, member);
  r.get = &get_member<Group, Member>;
  r.set = &set_member<Group, Member>;
  return r;
}

#define AIMPPI_FIELD(G, M)                                                \
  member_row<&PlannerOptions::G, &decltype(PlannerOptions::G)::M>(#G, #M, \
                                                                  &decltype(PlannerOptions::G)::M)

Row method_row() {
  Row r = blank<Method>("", "method");
  r.get = &get_top<&PlannerOptions::method>;
  r.set = &set_top<&PlannerOptions::method>;
  return r;
}

// A cost weight: >= 0, cost units (dimensionless) per unit of its term.
Row weight(Row r, const char* unit, const char* help) {
  return r.range(0.0, kInf).in(unit).says(help);
}

std::vector<OptionField> make_table() {
  std::vector<Row> t = {
      AIMPPI_FIELD(vehicle, wheelbase).range(0.5, 20).in("m").says("rear to front axle"),
      AIMPPI_FIELD(vehicle, length).range(0.5, 30).in("m").says("bumper to bumper"),
      AIMPPI_FIELD(vehicle, width).range(0.3, 5).in("m").says("body width"),
      AIMPPI_FIELD(vehicle, rear_overhang)
          .range(0, 30)
          .in("m")
          .says("rear bumper to rear axle, <= vehicle.length"),
      AIMPPI_FIELD(vehicle, max_steering).range(0.01, 1.5).in("rad").says("steering angle limit"),
      AIMPPI_FIELD(vehicle, max_steering_rate)
          .range(0.01, 10)
          .in("rad/s")
          .says("steering rate limit"),
      AIMPPI_FIELD(vehicle, max_accel).range(0.01, 20).in("m/s^2").says("strongest acceleration"),
      AIMPPI_FIELD(vehicle, max_decel)
          .range(0.01, 20)
          .in("m/s^2")
          .says("strongest braking (magnitude)"),
      AIMPPI_FIELD(vehicle, max_speed).range(0.1, 100).in("m/s").says("speed limit"),

      AIMPPI_FIELD(mppi, samples)
          .range(1, 65536)
          .says("M, sampled control sequences")
          .cli("samples"),
      AIMPPI_FIELD(mppi, steps).range(1, 400).says("T, horizon steps").cli("steps"),
      AIMPPI_FIELD(mppi, dt).range(1e-3, 1).in("s").says(
          "step length (the interaction-aware methods: 0.1)"),
      AIMPPI_FIELD(mppi, noise_accel_std)
          .range(0, 20)
          .in("m/s^2")
          .says("perturbation std of acceleration"),
      AIMPPI_FIELD(mppi, noise_steering_rate_std)
          .range(0, 10)
          .in("rad/s")
          .says("perturbation std of steering rate"),
      AIMPPI_FIELD(mppi, temperature)
          .range(1e-6, 1e9)
          .in("1")
          .says("beta of exp(-(S - rho)/beta), or its lower anchor with target_ess_fraction"),
      AIMPPI_FIELD(mppi, target_ess_fraction)
          .range(0, 1)
          .in("1")
          .says("beta chosen each cycle for this effective sample size / M; 0 = fixed beta"),
      AIMPPI_FIELD(mppi, include_nominal_sample).says("sample 0 is the unperturbed warm start"),
      AIMPPI_FIELD(mppi, ood_stop_fraction)
          .range(0, 0.5)
          .in("1")
          .says("samples drawn around a stop when agents are outside the training ranges")
          .cli("ood-stop-fraction"),
      AIMPPI_FIELD(mppi, recovery_fraction)
          .range(0, 0.5)
          .in("1")
          .says("samples drawn around a path-following plan when stopped off the path's heading"),
      AIMPPI_FIELD(mppi, recovery_speed)
          .range(0, 5)
          .in("m/s")
          .says("the ego counts as stopped for recovery_fraction at or below this speed"),
      AIMPPI_FIELD(mppi, recovery_heading)
          .range(0, 3.1416)
          .in("rad")
          .says("heading error to the path from which a stopped ego draws recovery samples"),
      AIMPPI_FIELD(mppi, recovery_delay)
          .range(0, 600)
          .in("s")
          .says("how long the ego is stopped off the path's heading before recovery samples"),
      AIMPPI_FIELD(mppi, seed).says("Philox key of the sampling noise"),

      weight(AIMPPI_FIELD(cost, w_lateral), "1/m^2", "squared distance to the path, per step"),
      weight(AIMPPI_FIELD(cost, w_heading), "1", "1 - cos(heading error), per step"),
      weight(AIMPPI_FIELD(cost, w_speed), "s^2/m^2", "squared speed error, per step"),
      weight(AIMPPI_FIELD(cost, w_accel), "s^4/m^2", "squared acceleration, per step"),
      weight(AIMPPI_FIELD(cost, w_steering_rate), "s^2/rad^2", "squared steering rate, per step"),
      weight(AIMPPI_FIELD(cost, w_steering), "1/rad^2", "squared steering angle, per step"),
      weight(AIMPPI_FIELD(cost, w_accel_change), "s^4/m^2",
             "squared change of acceleration between steps"),
      weight(AIMPPI_FIELD(cost, w_steering_rate_change), "s^2/rad^2",
             "squared change of steering rate between steps"),
      weight(AIMPPI_FIELD(cost, w_terminal_lateral), "1/m^2", "squared distance, last step"),
      weight(AIMPPI_FIELD(cost, w_terminal_heading), "1", "1 - cos(heading error), last step"),
      weight(AIMPPI_FIELD(cost, w_terminal_speed), "s^2/m^2", "squared speed error, last step"),
      AIMPPI_FIELD(cost, path_resolution)
          .range(0.05, 10)
          .in("m")
          .says("spacing of the resampled route"),

      AIMPPI_FIELD(execution, threads)
          .range(0, 1024)
          .says("worker threads of the planner's arena; 0 = all cores")
          .cli("threads"),
      AIMPPI_FIELD(execution, chunk_samples)
          .range(16, 65536)
          .says("samples per parallel task, a multiple of 16"),
      AIMPPI_FIELD(execution, max_route_points)
          .range(16, 1 << 20)
          .says("capacity of the resampled route"),

      AIMPPI_FIELD(fallback, decel)
          .range(0.1, 20)
          .in("m/s^2")
          .says("braking of the fallback plan (at most vehicle.max_decel)"),

      method_row().says("tracking, ours, b1-b4 (docs/planner.md)").cli("method"),

      AIMPPI_FIELD(prediction, model_path)
          .says("the predictor's safetensors file (all but tracking)")
          .cli("model"),
      AIMPPI_FIELD(prediction, clusters)
          .range(1, 64)
          .says("C, k-means clusters, <= mppi.samples")
          .cli("clusters"),
      AIMPPI_FIELD(prediction, rollouts)
          .range(1, 256)
          .says("B, predictor rollouts per cluster")
          .cli("rollouts"),
      AIMPPI_FIELD(prediction, max_agents).range(1, 64).says("nearest agents predicted"),
      AIMPPI_FIELD(prediction, agent_radius)
          .range(1e-3, 500)
          .in("m")
          .says("agents farther from the ego are ignored"),
      AIMPPI_FIELD(prediction, max_map_segments)
          .range(1, 4096)
          .says("nearest map segments given to the predictor"),
      AIMPPI_FIELD(prediction, map_radius)
          .range(1e-3, 1000)
          .in("m")
          .says("lanes are segmented within this distance"),
      AIMPPI_FIELD(prediction, top_k).range(0, 4096).says("top-K sampling; 0 = whole vocabulary"),
      AIMPPI_FIELD(prediction, temperature).range(1e-3, 100).in("1").says("sampling temperature"),
      AIMPPI_FIELD(prediction, kmeans_iterations)
          .range(0, 100)
          .says("Lloyd iterations after the k-means++ start"),
      AIMPPI_FIELD(prediction, precision)
          .says("the predictor's products: float32, or bf16 where the CPU has AVX512_BF16")
          .toggles(kPrecisionSwitches),
      AIMPPI_FIELD(prediction, check_ranges)
          .says("flag agents outside the model file's training ranges")
          .toggles(kNoRangeCheck),

      AIMPPI_FIELD(risk, sigma)
          .range(0.01, 20)
          .in("m")
          .says("std of every mixture component (>= R / 200)")
          .cli("sigma"),
      weight(AIMPPI_FIELD(risk, w_soft), "1", "cost per unit of collision probability per step")
          .cli("w-soft"),
      weight(AIMPPI_FIELD(risk, w_hard), "1", "cost per step above risk.threshold").cli("w-hard"),
      AIMPPI_FIELD(risk, threshold)
          .range(0, 1)
          .open(true, true)
          .in("1")
          .says("collision probability of the hard penalty")
          .cli("risk-threshold"),
      AIMPPI_FIELD(risk, circles).range(1, 4).says("circles covering each vehicle"),
      AIMPPI_FIELD(risk, estimator)
          .says("analytic disk probability, or monte_carlo draws")
          .toggles(kRiskMc),
      AIMPPI_FIELD(risk, mc_draws).range(16, 65536).says("Monte Carlo draws per agent and step"),
      AIMPPI_FIELD(risk, tabulated)
          .says("disk probability from a table instead of quadrature")
          .toggles(kRiskExact),
      AIMPPI_FIELD(risk, ood_sigma_scale)
          .range(1, 20)
          .in("1")
          .says("sigma factor of agents outside the training ranges")
          .cli("ood-sigma-scale"),
      AIMPPI_FIELD(risk, ood_worst_case)
          .says("flagged agents also scored on their constant-velocity path")
          .toggles(kNoWorstCase),

      AIMPPI_FIELD(budget, cycle_ms)
          .range(0, 10000)
          .in("ms")
          .says("soft deadline of a cycle; 0 = none")
          .cli("budget-ms"),
  };
  return {t.begin(), t.end()};
}

#undef AIMPPI_FIELD

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

Status bound_error(const OptionField& f, const std::string& value) {
  std::string rule = f.type == FieldType::kDouble ? "finite and " : "";
  const std::string bounds = option_bounds(f);
  if (!bounds.empty() && (bounds[0] == '[' || bounds[0] == '(')) rule += "in ";
  rule += bounds;
  return Status::format(StatusCode::kInvalidOption, "%s = %s: must be %s", f.name().c_str(),
                        value.c_str(), rule.c_str());
}

bool inside(const OptionField& f, double v) {
  if (v < f.min || v > f.max) return false;
  if (f.min_open && v == f.min) return false;
  if (f.max_open && v == f.max) return false;
  return true;
}

}  // namespace

std::string option_bounds(const OptionField& f) {
  if (f.type == FieldType::kChoice) {
    std::string names;
    for (const char* c : f.choices) {
      if (!names.empty()) names += '|';
      names += c;
    }
    return names;
  }
  if (f.type != FieldType::kInt && f.type != FieldType::kDouble) return "";
  std::string out;
  if (std::isinf(f.max)) {
    out = f.min_open ? "> " : ">= ";
    out += number(f.min);
  } else if (std::isinf(f.min)) {
    out = f.max_open ? "< " : "<= ";
    out += number(f.max);
  } else {
    out.push_back(f.min_open ? '(' : '[');
    out += number(f.min);
    out += ", ";
    out += number(f.max);
    out.push_back(f.max_open ? ')' : ']');
  }
  return out;
}

std::string OptionField::name() const {
  return *group == '\0' ? std::string(member) : std::string(group) + "." + member;
}

std::span<const OptionField> option_fields() {
  static const std::vector<OptionField> table = make_table();
  return table;
}

const OptionField* find_option(std::string_view name) {
  for (const OptionField& f : option_fields()) {
    if (f.name() == name) return &f;
  }
  return nullptr;
}

std::string format_option(const OptionValue& value) {
  switch (value.index()) {
    case 0:
      return std::get<bool>(value) ? "true" : "false";
    case 1:
      return std::to_string(std::get<std::int64_t>(value));
    case 2:
      return std::to_string(std::get<std::uint64_t>(value));
    case 3:
      return number(std::get<double>(value));
    default:
      return std::get<std::string>(value);
  }
}

Status check_option(const OptionField& f, const OptionValue& v) {
  const auto wrong = [&](const char* what) {
    return Status::format(StatusCode::kInvalidOption, "%s: must be %s", f.name().c_str(), what);
  };
  switch (f.type) {
    case FieldType::kBool:
      return std::holds_alternative<bool>(v) ? Status::ok() : wrong("true or false");
    case FieldType::kUint64:
      return std::holds_alternative<std::uint64_t>(v) ? Status::ok() : wrong("an integer >= 0");
    case FieldType::kText:
      return std::holds_alternative<std::string>(v) ? Status::ok() : wrong("a string");
    case FieldType::kInt: {
      if (!std::holds_alternative<std::int64_t>(v)) return wrong("an integer");
      const auto i = std::get<std::int64_t>(v);
      return inside(f, static_cast<double>(i)) ? Status::ok() : bound_error(f, std::to_string(i));
    }
    case FieldType::kDouble: {
      if (!std::holds_alternative<double>(v)) return wrong("a number");
      const double d = std::get<double>(v);
      return std::isfinite(d) && inside(f, d) ? Status::ok() : bound_error(f, number(d));
    }
    case FieldType::kChoice: {
      if (std::holds_alternative<std::string>(v)) {
        for (const char* c : f.choices) {
          if (std::get<std::string>(v) == c) return Status::ok();
        }
      }
      std::string names;
      for (const char* c : f.choices) names += (names.empty() ? "" : ", ") + std::string(c);
      return Status::format(StatusCode::kInvalidOption, "%s = %s: must be one of %s",
                            f.name().c_str(), format_option(v).c_str(), names.c_str());
    }
  }
  return wrong("of a known type");
}

Status set_option(const OptionField& f, const OptionValue& v, PlannerOptions* options) {
  if (Status s = check_option(f, v); !s) return s;
  f.set(*options, v);
  return Status::ok();
}

Status check_group(const PlannerOptions& options, std::string_view group) {
  for (const OptionField& f : option_fields()) {
    if (group != f.group) continue;
    if (Status s = check_option(f, f.get(options)); !s) return s;
  }
  return Status::ok();
}

}  // namespace aimppi
