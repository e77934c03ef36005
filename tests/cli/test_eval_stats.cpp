// The intervals (apps/eval_tables.cpp) and paired tests (apps/eval_stats.cpp)
// of `aimppi eval` on hand-made records whose counts are known: Wilson and
// bootstrap intervals per method, McNemar on the discordant seeds, Wilcoxon on the paired times
// (seeds where both finished), Holm across the compared methods, pairs only
// on common seeds and never with a failed run.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/stats.hpp"
#include "eval_stats.hpp"
#include "eval_tables.hpp"

namespace aimppi::cli {
namespace {

using nlohmann::json;

json record(const std::string& method, int run, bool done, bool collision, double time) {
  return {{"scenario", "onramp-merge"},
          {"method", method},
          {"run", run},
          {"seed", 1000 + run},
          {"coop", 0.5},
          {"metrics",
           {{"mean_velocity", 5.0 + 0.1 * run},
            {"task_done", done},
            {"task_time", done ? json(time) : json(nullptr)},
            {"gap_after_merge", nullptr},
            {"travelled_distance", 50.0},
            {"collision", collision},
            {"deadlock", !done && !collision}}},
          {"plan_ms_mean", 10.0},
          {"fallback_steps", 0},
          {"degraded_steps", 0}};
}

// 12 seeds. Ours finishes all but run 11 (deadlock) in 8 + run/10 s;
// b1 collides in runs 0-5 and finishes the rest 1 s slower than ours;
// b2 finishes all, in ours' time plus 0.5 s at odd runs and 0 at even ones,
// and has run 3 failed (an error record).
std::vector<json> records() {
  std::vector<json> r;
  for (int i = 0; i < 12; ++i) {
    const double t = 8.0 + 0.1 * i;
    r.push_back(record("ours", i, i != 11, false, t));
    r.push_back(record("b1", i, i >= 6, i < 6, t + 1.0));
    if (i == 3) {
      r.push_back({{"scenario", "onramp-merge"},
                   {"method", "b2"},
                   {"run", 3},
                   {"seed", 1003},
                   {"coop", 0.5},
                   {"error", "failed"}});
    } else {
      r.push_back(record("b2", i, true, false, t + (i % 2 ? 0.5 : 0.0)));
    }
  }
  return r;
}

json summary_of(const std::vector<json>& r) {
  json s = summarize_records(r, {"onramp-merge"}, {"ours", "b1", "b2"}, 12);
  add_paired_tests(r, "ours", &s);
  return s;
}

TEST(EvalStats, IntervalsFromTheCounts) {
  const json s = summary_of(records());
  const json& b1 = s["scenarios"]["onramp-merge"]["b1"];
  EXPECT_EQ(b1["collisions"].get<int>(), 6);
  const sim::Interval w = sim::wilson(6, 12);
  EXPECT_DOUBLE_EQ(b1["collision_ci"][0].get<double>(), w.lo);
  EXPECT_DOUBLE_EQ(b1["collision_ci"][1].get<double>(), w.hi);
  const json& b2 = s["scenarios"]["onramp-merge"]["b2"];
  EXPECT_EQ(b2["success"].get<int>(), 11);  // the failed run is not counted
  const sim::Interval w2 = sim::wilson(11, 11);
  EXPECT_DOUBLE_EQ(b2["success_ci"][0].get<double>(), w2.lo);
  const json& ours = s["scenarios"]["onramp-merge"]["ours"];
  const double mean = ours["task_time"]["mean"].get<double>();
  EXPECT_LE(ours["task_time"]["ci"][0].get<double>(), mean);
  EXPECT_GE(ours["task_time"]["ci"][1].get<double>(), mean);
  EXPECT_LT(ours["task_time"]["ci"][0].get<double>(), ours["task_time"]["ci"][1].get<double>());
}

TEST(EvalStats, PairedTestsOnCommonSeedsWithHolm) {
  const json s = summary_of(records());
  const json& m = s["paired"]["onramp-merge"]["methods"];
  ASSERT_TRUE(m.contains("b1") && m.contains("b2"));
  EXPECT_FALSE(m.contains("ours"));
  // Collisions: only b1 had them (6 seeds), ours none.
  EXPECT_EQ(m["b1"]["collision"]["ref_only"].get<int>(), 0);
  EXPECT_EQ(m["b1"]["collision"]["other_only"].get<int>(), 6);
  EXPECT_DOUBLE_EQ(m["b1"]["collision"]["p"].get<double>(), sim::mcnemar_p(0, 6));
  // Success: ours only in runs 0-5; b1 only in run 11.
  EXPECT_EQ(m["b1"]["success"]["ref_only"].get<int>(), 6);
  EXPECT_EQ(m["b1"]["success"]["other_only"].get<int>(), 1);
  // b2 against ours: run 3 failed, so 11 pairs; b2 only succeeded in run 11.
  EXPECT_EQ(m["b2"]["success"]["other_only"].get<int>(), 1);
  EXPECT_EQ(m["b2"]["success"]["ref_only"].get<int>(), 0);
  // Times, seeds where both finished: b1 runs 6-10 (ours 1 s faster).
  EXPECT_EQ(m["b1"]["task_time"]["pairs"].get<int>(), 5);
  EXPECT_NEAR(m["b1"]["task_time"]["median_difference"].get<double>(), -1.0, 1e-9);
  EXPECT_DOUBLE_EQ(m["b1"]["task_time"]["p"].get<double>(),
                   sim::wilcoxon_p({-1.0, -1.0, -1.0, -1.0, -1.0}));
  // b2: runs 0-10 without 3 -> 10 pairs, differences -0.5 at odd runs.
  EXPECT_EQ(m["b2"]["task_time"]["pairs"].get<int>(), 10);
  // Holm over {b1, b2} per measure.
  for (const char* measure : {"success", "collision", "deadlock", "task_time", "mean_velocity"}) {
    const std::vector<double> p = {m["b1"][measure]["p"].get<double>(),
                                   m["b2"][measure]["p"].get<double>()};
    const std::vector<double> h = sim::holm(p);
    EXPECT_DOUBLE_EQ(m["b1"][measure]["p_holm"].get<double>(), h[0]) << measure;
    EXPECT_DOUBLE_EQ(m["b2"][measure]["p_holm"].get<double>(), h[1]) << measure;
  }
}

TEST(EvalStats, TablesCarryTheIntervalsAndTheTests) {
  const json s = summary_of(records());
  const std::string t = format_tables(s);
  EXPECT_NE(t.find("| MR 95% | CR 95% | DL 95% | Time 95% [s] | Vel. 95% [m/s] |"),
            std::string::npos);
  // Baseline 1's collision interval in percent, as the table prints it.
  const sim::Interval w = sim::wilson(6, 12);
  char cell[64];
  std::snprintf(cell, sizeof(cell), "[%.0f, %.0f]", 100 * w.lo, 100 * w.hi);
  EXPECT_NE(t.find(cell), std::string::npos) << t;
  const std::string p = format_paired_tables(s);
  EXPECT_NE(p.find("| b1 | 6 / 1, p "), std::string::npos) << p;
  EXPECT_NE(p.find("Holm"), std::string::npos);
}

TEST(EvalStats, NoReferenceNoPairedTests) {
  const std::vector<json> r = records();
  json s = summarize_records(r, {"onramp-merge"}, {"b1", "b2"}, 12);
  add_paired_tests(r, "ours", &s);
  EXPECT_FALSE(s.contains("paired"));
  EXPECT_TRUE(format_paired_tables(s).empty());
}

}  // namespace
}  // namespace aimppi::cli
