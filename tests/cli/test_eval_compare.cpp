// `aimppi eval-compare` (apps/eval_compare.cpp): rows from several eval
// folders, renamed, paired against the first row; folders that would not be
// paired, missing methods and malformed row specs are refused by name.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cli.hpp"
#include "eval_compare.hpp"
#include "eval_records.hpp"

namespace aimppi::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json record(const std::string& method, int run, bool collision, double time, const json& settings) {
  return {{"scenario", "left-turn"},
          {"method", method},
          {"run", run},
          {"seed", 3000 + run},
          {"coop", 0.5},
          {"settings_id", settings_id(settings)},
          {"metrics",
           {{"mean_velocity", 5.0},
            {"task_done", !collision},
            {"task_time", collision ? json(nullptr) : json(time)},
            {"gap_after_merge", nullptr},
            {"collision", collision},
            {"deadlock", false},
            {"max_stopped_time", 0.0},
            {"travelled_distance", 42.0},
            {"duration", 9.0}}},
          {"plan_ms_mean", 50.0},
          {"fallback_steps", 0},
          {"degraded_steps", 0}};
}

json settings(int rollouts, std::uint64_t base_seed = 3000) {
  return {{"set", "drawn"},
          {"base_seed", base_seed},
          {"runs", 10},
          {"rollouts", rollouts},
          {"risk", {{"w_hard", 1000.0}}}};
}

// A folder with `runs` records of each method; `collide` collides in its
// first `collisions` runs and is 0.1 s slower in every run.
std::string folder(const std::string& name, const json& s, const std::vector<std::string>& methods,
                   const std::string& collide = "", int collisions = 0) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("eval_compare_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "eval.json") << s.dump(2) << "\n";
  std::ofstream rec(dir / "runs.jsonl");
  for (const auto& m : methods) {
    for (int i = 0; i < 10; ++i) {
      const bool hit = m == collide && i < collisions;
      rec << record(m, i, hit, 6.0 + 0.01 * i + (m == collide ? 0.1 : 0.0), s).dump() << "\n";
    }
  }
  rec << "{cut\n";  // an interrupted line: dropped, counted
  return dir.string();
}

TEST(EvalCompare, RowSpecs) {
  const CompareRow a = parse_compare_row("B8=/tmp/x");
  EXPECT_EQ(a.name, "B8");
  EXPECT_EQ(a.dir, "/tmp/x");
  EXPECT_EQ(a.method, "ours");
  const CompareRow b = parse_compare_row("b4 frozen=/tmp/y:b4");
  EXPECT_EQ(b.name, "b4 frozen");
  EXPECT_EQ(b.dir, "/tmp/y");
  EXPECT_EQ(b.method, "b4");
  for (const char* bad : {"noequals", "=dir", "name=", "n=dir:", "n=:b4"}) {
    EXPECT_THROW(parse_compare_row(bad), UsageError) << bad;
  }
}

TEST(EvalCompare, RowsAreRenamedAndPairedAgainstTheFirst) {
  const std::string ref = folder("ref", settings(16), {"ours", "b1"});
  const std::string var = folder("var", settings(8), {"ours"}, "ours", 6);
  const std::vector<CompareRow> rows = {
      {"default", ref, "ours"}, {"B8", var, "ours"}, {"b1", ref, "b1"}};
  std::vector<EvalFolder> folders;
  for (const auto& r : rows) folders.push_back(read_eval_folder(r.dir));
  EXPECT_EQ(folders[0].records.size(), 20u);
  EXPECT_EQ(folders[0].dropped, 1);
  const json s = compare_rows(rows, folders, {"left-turn"});
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["scenarios"]["left-turn"]["B8"]["collisions"].get<int>(), 6);
  EXPECT_EQ(s["scenarios"]["left-turn"]["default"]["collisions"].get<int>(), 0);
  const json& p = s["paired"]["left-turn"];
  EXPECT_EQ(p["reference"].get<std::string>(), "default");
  EXPECT_EQ(p["methods"]["B8"]["collision"]["other_only"].get<int>(), 6);
  EXPECT_EQ(p["methods"]["B8"]["collision"]["ref_only"].get<int>(), 0);
  // McNemar exact, 0 / 6: p = 2 * 0.5^6.
  EXPECT_NEAR(p["methods"]["B8"]["collision"]["p"].get<double>(), 2.0 / 64.0, 1e-12);
  EXPECT_EQ(p["methods"]["b1"]["collision"]["other_only"].get<int>(), 0);
  // The variant's settings that differ are named; the reference's own row has none.
  EXPECT_TRUE(s["rows"][0]["settings_differences"].empty());
  ASSERT_EQ(s["rows"][1]["settings_differences"].size(), 1u);
  EXPECT_EQ(s["rows"][1]["settings_differences"][0].get<std::string>(), "rollouts: 8 (ref 16)");
  const std::string md = format_compare(s);
  EXPECT_NE(md.find("| B8 |"), std::string::npos);
  // The ablation line: 6 of 10 collided, McNemar 0 / 6 against the reference (p 1/32, Holm over two
  // rows 1/16).
  EXPECT_NE(md.find("| left-turn | B8 | 4/10 ["), std::string::npos) << md;
  EXPECT_NE(md.find("| 6/10 ["), std::string::npos) << md;
  EXPECT_NE(md.find("| 0 / 6, 0.06"), std::string::npos) << md;
  EXPECT_NE(md.find("default against each method"), std::string::npos);
}

TEST(EvalCompare, UnpairedFoldersAndMissingMethodsAreRefused) {
  const std::string ref = folder("ref2", settings(16), {"ours"});
  const std::string other_seeds = folder("seeds", settings(16, 5000), {"ours"});
  std::vector<EvalFolder> f = {read_eval_folder(ref), read_eval_folder(other_seeds)};
  try {
    compare_rows({{"a", ref, "ours"}, {"b", other_seeds, "ours"}}, f, {"left-turn"});
    FAIL() << "other seeds were accepted";
  } catch (const UsageError& e) {
    EXPECT_NE(e.message.find("base_seed"), std::string::npos) << e.message;
  }
  f[1] = read_eval_folder(ref);
  EXPECT_THROW(compare_rows({{"a", ref, "ours"}, {"b", ref, "b3"}}, f, {"left-turn"}), UsageError);
  EXPECT_THROW(compare_rows({{"a", ref, "ours"}, {"a", ref, "ours"}}, f, {"left-turn"}),
               UsageError);
  EXPECT_THROW(read_eval_folder((fs::path(::testing::TempDir()) / "no_such_eval").string()),
               UsageError);
}

}  // namespace
}  // namespace aimppi::cli
