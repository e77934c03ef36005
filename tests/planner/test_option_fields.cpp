// The option table (aimppi/option_fields.hpp): it covers every field the
// structs' validate() check, its bounds are the ones validate() enforces
// (with open ends where it says so), and the JSON form reads back what it
// writes and names what it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "aimppi/aimppi.hpp"
#include "aimppi/option_fields.hpp"

namespace aimppi {
namespace {

// Options on which every group is validated (prediction and risk only for
// an interaction-aware method).
PlannerOptions checked() {
  PlannerOptions o;
  o.method = Method::kOurs;
  o.prediction.model_path = "model.safetensors";
  return o;
}

Status set_number(const OptionField& f, double v, PlannerOptions* o) {
  if (f.type == FieldType::kInt) {
    f.set(*o, OptionValue(static_cast<std::int64_t>(v)));
  } else {
    f.set(*o, OptionValue(v));
  }
  return o->validate();
}

TEST(OptionFields, NamesAreUniqueAndFound) {
  std::set<std::string> names;
  for (const OptionField& f : option_fields()) {
    EXPECT_TRUE(names.insert(f.name()).second) << f.name();
    EXPECT_EQ(find_option(f.name()), &f);
    EXPECT_NE(std::string(f.help), "") << f.name();
  }
  EXPECT_EQ(find_option("mppi.nonexistent"), nullptr);
  EXPECT_GE(names.size(), 55u);
}

TEST(OptionFields, DefaultsAreInsideTheirBounds) {
  const PlannerOptions d = checked();
  for (const OptionField& f : option_fields()) {
    EXPECT_TRUE(check_option(f, f.get(d)).is_ok()) << f.name();
  }
}

// Every bounded number: validate() refuses a value just beyond each finite
// end and names the field, and accepts a closed end itself. So no field of
// the table is left out of its struct's validate().
TEST(OptionFields, ValidateEnforcesEveryBound) {
  for (const OptionField& f : option_fields()) {
    if (f.type != FieldType::kInt && f.type != FieldType::kDouble) continue;
    const double step = f.type == FieldType::kInt ? 1.0 : 1e-9 * std::max(1.0, std::abs(f.max));
    for (int end = 0; end < 2; ++end) {
      const double bound = end == 0 ? f.min : f.max;
      if (std::isinf(bound)) continue;
      const bool open = end == 0 ? f.min_open : f.max_open;
      const double beyond =
          end == 0 ? bound - std::max(step, std::abs(bound) * 1e-6) : bound + std::max(step, 1e-6);
      PlannerOptions o = checked();
      const Status s = set_number(f, beyond, &o);
      EXPECT_EQ(s.code(), StatusCode::kInvalidOption) << f.name() << " = " << beyond;
      EXPECT_NE(std::string(s.message()).find(f.name()), std::string::npos)
          << f.name() << ": " << s.message();
      PlannerOptions at = checked();
      // A closed end is allowed, unless a cross-field rule forbids it there.
      // (length/rear_overhang, samples/clusters, sigma/ood_sigma_scale, the
      // time grid, chunks of 16.)
      static const std::set<std::string> kCrossed = {
          "vehicle.length", "vehicle.rear_overhang", "mppi.samples", "mppi.steps",
          "mppi.dt",        "prediction.clusters",   "risk.sigma",   "execution.chunk_samples"};
      const bool crossed = kCrossed.count(f.name()) != 0;
      if (!open && !crossed) {
        EXPECT_TRUE(set_number(f, bound, &at).is_ok()) << f.name() << " = " << bound;
      }
      if (open) {
        EXPECT_FALSE(set_number(f, bound, &at).is_ok()) << f.name() << " = " << bound;
      }
    }
  }
}

TEST(OptionFields, NonFiniteDoublesAndUnknownChoicesAreRefused) {
  for (const OptionField& f : option_fields()) {
    if (f.type == FieldType::kDouble) {
      for (double v :
           {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        EXPECT_FALSE(check_option(f, OptionValue(v)).is_ok()) << f.name();
      }
    }
    if (f.type == FieldType::kChoice) {
      const Status s = check_option(f, OptionValue(std::string("nonsense")));
      EXPECT_NE(std::string(s.message()).find("must be one of"), std::string::npos) << s.message();
    }
  }
  PlannerOptions o;
  o.prediction.precision = static_cast<Precision>(7);
  o.method = Method::kOurs;
  o.prediction.model_path = "m";
  EXPECT_NE(std::string(o.validate().message()).find("prediction.precision"), std::string::npos);
}

TEST(OptionFields, TextParsing) {
  OptionValue v;
  ASSERT_TRUE(parse_option(*find_option("method"), "predict-then-plan", &v).is_ok());
  EXPECT_EQ(std::get<std::string>(v), "b1");
  EXPECT_FALSE(parse_option(*find_option("method"), "b9", &v).is_ok());
  EXPECT_FALSE(parse_option(*find_option("mppi.samples"), "12x", &v).is_ok());
  EXPECT_FALSE(parse_option(*find_option("mppi.samples"), "0", &v).is_ok());
  ASSERT_TRUE(parse_option(*find_option("mppi.seed"), "0x10", &v).is_ok());
  EXPECT_EQ(std::get<std::uint64_t>(v), 16u);
  EXPECT_FALSE(parse_option(*find_option("mppi.seed"), "-1", &v).is_ok());
  EXPECT_FALSE(parse_option(*find_option("risk.threshold"), "1", &v).is_ok());  // open end
  ASSERT_TRUE(parse_option(*find_option("risk.tabulated"), "false", &v).is_ok());
  EXPECT_FALSE(std::get<bool>(v));
  EXPECT_EQ(format_option(OptionValue(0.6)), "0.6");
}

TEST(OptionFields, JsonRoundTrip) {
  PlannerOptions o = checked();
  o.mppi.samples = 512;
  o.mppi.seed = 0xfedcba9876543210ull;  // beyond a double's exact integers
  o.risk.estimator = RiskEstimator::kMonteCarlo;
  o.prediction.precision = Precision::kFloat32;
  o.risk.sigma = 0.45;
  o.prediction.check_ranges = false;
  const std::string text = options_to_json(o);
  PlannerOptions back;
  ASSERT_TRUE(options_from_json(text, &back).is_ok());
  EXPECT_EQ(options_to_json(back), text);
  EXPECT_EQ(back.mppi.seed, o.mppi.seed);
  EXPECT_EQ(back.method, Method::kOurs);
  EXPECT_EQ(back.risk.estimator, RiskEstimator::kMonteCarlo);
  // A part is enough; the rest keeps its values.
  PlannerOptions part;
  ASSERT_TRUE(options_from_json(R"({"mppi": {"samples": 64}, "method": "b2"})", &part).is_ok());
  EXPECT_EQ(part.mppi.samples, 64);
  EXPECT_EQ(part.method, Method::kRecedingHorizon);
  EXPECT_EQ(part.mppi.steps, PlannerOptions().mppi.steps);
}

TEST(OptionFields, JsonErrorsAreNamedAndChangeNothing) {
  const struct {
    const char* json;
    const char* named;
  } cases[] = {
      {R"({"mppi": {"sampels": 64}})", "mppi.sampels"},
      {R"({"mppi": {"samples": 0}})", "mppi.samples"},
      {R"({"mppi": {"samples": 1.5}})", "mppi.samples"},
      {R"({"risk": {"threshold": 1.0}})", "risk.threshold"},
      {R"({"risk": {"estimator": "exact"}})", "risk.estimator"},
      {R"({"mppi": {"seed": -3}})", "mppi.seed"},
      {R"({"method": 3})", "method"},
      {R"({"lanes": 3})", "lanes"},
      {R"([1, 2])", "not a JSON object"},
  };
  for (const auto& c : cases) {
    PlannerOptions o;
    o.mppi.steps = 20;
    const Status s = options_from_json(std::string(R"({"mppi": {"steps": 30}})"), &o);
    ASSERT_TRUE(s.is_ok());
    PlannerOptions before = o;
    const Status bad = options_from_json(c.json, &o);
    EXPECT_EQ(bad.code(), StatusCode::kInvalidOption) << c.json;
    EXPECT_NE(std::string(bad.message()).find(c.named), std::string::npos) << bad.message();
    EXPECT_EQ(options_to_json(o), options_to_json(before)) << c.json;
  }
}

TEST(OptionFields, TableJsonHasDefaultsAndTheTimeGrid) {
  const auto j = nlohmann::json::parse(option_table_json());
  EXPECT_EQ(j["time_grid"]["steps_per_token"], kStepsPerToken);
  bool seen = false;
  for (const auto& f : j["fields"]) {
    if (f["name"] == "risk.sigma") {
      seen = true;
      EXPECT_DOUBLE_EQ(f["default"].get<double>(), RiskOptions().sigma);
      EXPECT_EQ(f["unit"], "m");
      EXPECT_EQ(f["flag"], "sigma");
    }
  }
  EXPECT_TRUE(seen);
}

}  // namespace
}  // namespace aimppi
