// The record reader of `aimppi eval` resume (apps/eval_records.cpp): what
// counts as a finished run, what is dropped and why, and the folder checks
// around eval.json (issue 15: a mistyped field counted as done, records of
// other settings reused when eval.json was missing, cut lines kept silently).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.hpp"
#include "eval_records.hpp"

namespace aimppi::cli {
namespace {

using nlohmann::json;

json good_record(int run, const std::string& id) {
  return {{"scenario", "onramp-merge"},
          {"method", "ours"},
          {"run", run},
          {"seed", 1000 + run},
          {"coop", 1.0},
          {"settings_id", id},
          {"metrics",
           {{"mean_velocity", 7.5},
            {"task_done", true},
            {"task_time", 6.1},
            {"gap_after_merge", nullptr},
            {"collision", false},
            {"deadlock", false},
            {"max_stopped_time", 0.0},
            {"travelled_distance", 80.0},
            {"duration", 12.0}}},
          {"plan_ms_mean", 9.0},
          {"fallback_steps", 0},
          {"degraded_steps", 0}};
}

TEST(EvalRecords, AGoodRecordPasses) {
  EXPECT_EQ(check_record(good_record(3, "x"), 1000), "");
  json failed = good_record(1, "x");
  failed.erase("metrics");
  failed["error"] = "scenario: bad";
  EXPECT_EQ(check_record(failed, 1000), "");
  // ood_steps (steps whose plan was outside the training ranges) is
  // optional: records made before it resume.
  json ood = good_record(4, "x");
  ood["ood_steps"] = 12;
  EXPECT_EQ(check_record(ood, 1000), "");
  // So is recovery_steps (steps that drew recovery samples).
  ood["recovery_steps"] = 3;
  EXPECT_EQ(check_record(ood, 1000), "");
}

TEST(EvalRecords, EachBadFieldIsNamed) {
  const struct {
    const char* named;
    void (*apply)(json&);
  } cases[] = {
      {"metrics.mean_velocity", [](json& r) { r["metrics"]["mean_velocity"] = "fast"; }},
      {"metrics.travelled_distance", [](json& r) { r["metrics"].erase("travelled_distance"); }},
      {"metrics.collision", [](json& r) { r["metrics"]["collision"] = 0; }},
      {"metrics.task_time", [](json& r) { r["metrics"]["task_time"] = nullptr; }},
      {"metrics.gap_after_merge", [](json& r) { r["metrics"]["gap_after_merge"] = "none"; }},
      {"plan_ms_mean", [](json& r) { r["plan_ms_mean"] = json::array(); }},
      {"fallback_steps", [](json& r) { r["fallback_steps"] = -1; }},
      {"ood_steps", [](json& r) { r["ood_steps"] = -2; }},
      {"ood_steps", [](json& r) { r["ood_steps"] = "none"; }},
      {"recovery_steps", [](json& r) { r["recovery_steps"] = -1; }},
      {"recovery_steps", [](json& r) { r["recovery_steps"] = 0.5; }},
      {"seed", [](json& r) { r["seed"] = 1.5; }},
      {"seed", [](json& r) { r["seed"] = 2000; }},  // not base + run
      {"scenario", [](json& r) { r["scenario"] = 7; }},
      {"metrics", [](json& r) { r.erase("metrics"); }},
      {"error", [](json& r) { r["error"] = 1; }},
      {"settings_id", [](json& r) { r["settings_id"] = 5; }},
  };
  for (const auto& c : cases) {
    json r = good_record(2, "x");
    c.apply(r);
    const std::string e = check_record(r, 1000);
    EXPECT_NE(e.find(c.named), std::string::npos) << c.named << ": '" << e << "'";
  }
  EXPECT_EQ(check_record(json::array(), 1000), "not a JSON object");
}

TEST(EvalRecords, ScanKeepsValidRecordsAndSaysWhatItDropped) {
  const std::string id = "00000000000000aa";
  json mistyped = good_record(1, id);
  mistyped["metrics"]["mean_velocity"] = "7.5";
  std::ostringstream text;
  text << good_record(0, id).dump() << "\n"
       << mistyped.dump() << "\n"
       << "\n"                                               // blank: skipped
       << good_record(0, id).dump() << "\n"                  // duplicate
       << good_record(2, "00000000000000bb").dump() << "\n"  // other settings
       << "garbage\n"
       << good_record(3, id).dump() << "\n"
       << R"({"scenario": "onramp-)";  // cut by an interruption
  const RecordScan s = scan_records(text.str(), id, 1000);
  ASSERT_EQ(s.records.size(), 2u);
  EXPECT_EQ(s.records[0]["run"], 0);
  EXPECT_EQ(s.records[1]["run"], 3);
  ASSERT_EQ(s.dropped.size(), 5u);
  EXPECT_EQ(s.dropped[0].line, 2u);
  EXPECT_NE(s.dropped[0].reason.find("metrics.mean_velocity"), std::string::npos);
  EXPECT_EQ(s.dropped[1].line, 4u);
  EXPECT_NE(s.dropped[1].reason.find("second record"), std::string::npos);
  EXPECT_NE(s.dropped[2].reason.find("other settings"), std::string::npos);
  EXPECT_EQ(s.dropped[3].text, "garbage");
  EXPECT_NE(s.dropped[4].reason.find("cut by an interruption"), std::string::npos);
  EXPECT_EQ(s.without_settings_id, 0);
}

class Folder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("aimppi_eval_records_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  std::string read(const std::string& name) {
    std::ifstream in(dir_ / name);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path dir_;
  const json settings_ = {{"runs", 4}, {"base_seed", 1000}};
};

TEST_F(Folder, MissingEvalJsonWithForeignRecordsIsRefused) {
  const std::string mine = settings_id(settings_);
  json unstamped = good_record(0, mine);
  unstamped.erase("settings_id");
  for (const json& foreign : {unstamped, good_record(1, "ffffffffffffffff")}) {
    write("runs.jsonl", good_record(2, mine).dump() + "\n" + foreign.dump() + "\n");
    std::ostringstream log;
    EXPECT_THROW(resume_folder(dir_.string(), settings_, 1000, log), UsageError);
    EXPECT_FALSE(std::filesystem::exists(dir_ / "eval.json")) << "eval.json must not be claimed";
  }
}

TEST_F(Folder, MissingEvalJsonWithOwnRecordsResumes) {
  const std::string mine = settings_id(settings_);
  write("runs.jsonl", good_record(0, mine).dump() + "\n" + good_record(1, mine).dump() + "\n");
  std::ostringstream log;
  EXPECT_EQ(resume_folder(dir_.string(), settings_, 1000, log).size(), 2u);
  EXPECT_EQ(json::parse(read("eval.json")), settings_);
  EXPECT_EQ(log.str(), "");
}

TEST_F(Folder, OtherSettingsInEvalJsonAreRefused) {
  write("eval.json", json{{"runs", 5}}.dump());
  std::ostringstream log;
  EXPECT_THROW(resume_folder(dir_.string(), settings_, 1000, log), UsageError);
}

TEST_F(Folder, ADrawnSetGrowsKeepingItsRuns) {
  const json small = {{"runs", 2}, {"base_seed", 1000}, {"set", "drawn"}};
  json large = small;
  large["runs"] = 5;
  write("eval.json", small.dump());
  const std::string old_id = settings_id(small);
  json foreign = good_record(1, "ffffffffffffffff");
  write("runs.jsonl", good_record(0, old_id).dump() + "\n" + good_record(1, old_id).dump() + "\n" +
                          foreign.dump() + "\n");
  std::ostringstream log;
  const auto records = resume_folder(dir_.string(), large, 1000, log);
  ASSERT_EQ(records.size(), 2u);
  for (const auto& r : records) EXPECT_EQ(r["settings_id"], settings_id(large));
  EXPECT_EQ(records[1]["metrics"], good_record(1, old_id)["metrics"]);
  EXPECT_EQ(json::parse(read("eval.json")), large);
  EXPECT_NE(log.str().find("grows from 2 to 5"), std::string::npos) << log.str();
  // The record of other settings is not adopted: it is moved aside.
  EXPECT_EQ(read("runs.rejected.jsonl"), foreign.dump() + "\n");
  std::ostringstream again;
  EXPECT_EQ(resume_folder(dir_.string(), large, 1000, again).size(), 2u);
  EXPECT_EQ(again.str(), "");
}

TEST_F(Folder, OnlyADrawnSetGrowsAndNothingShrinks) {
  const json sweep_small = {{"runs", 2}, {"base_seed", 1000}};
  const json drawn_small = {{"runs", 2}, {"base_seed", 1000}, {"set", "drawn"}};
  const struct {
    json before, now;
  } refused[] = {
      // the sweep's cooperativeness grid depends on the number of runs
      {sweep_small, {{"runs", 5}, {"base_seed", 1000}}},
      // fewer runs
      {{{"runs", 5}, {"base_seed", 1000}, {"set", "drawn"}}, drawn_small},
      // more runs and another difference
      {drawn_small, {{"runs", 5}, {"base_seed", 1001}, {"set", "drawn"}}},
  };
  for (const auto& c : refused) {
    write("eval.json", c.before.dump());
    std::ostringstream log;
    EXPECT_THROW(resume_folder(dir_.string(), c.now, 1000, log), UsageError) << c.now.dump();
    EXPECT_EQ(json::parse(read("eval.json")), c.before);
  }
}

TEST_F(Folder, DroppedLinesAreNamedMovedAndTheFileRewritten) {
  write("eval.json", settings_.dump());
  const std::string mine = settings_id(settings_);
  json bad = good_record(1, mine);
  bad["plan_ms_mean"] = "slow";
  json old = good_record(2, mine);
  old.erase("settings_id");  // written before ids: eval.json vouches for it
  write("runs.jsonl", good_record(0, mine).dump() + "\n" + bad.dump() + "\n" + old.dump() +
                          "\n{\"scenario\": \"onr");
  std::ostringstream log;
  const auto records = resume_folder(dir_.string(), settings_, 1000, log);
  EXPECT_EQ(records.size(), 2u);
  EXPECT_NE(log.str().find("line 2 dropped: plan_ms_mean"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("line 4 dropped: not valid JSON"), std::string::npos) << log.str();
  EXPECT_EQ(read("runs.jsonl"), records[0].dump() + "\n" + records[1].dump() + "\n");
  EXPECT_EQ(read("runs.rejected.jsonl"), bad.dump() + "\n{\"scenario\": \"onr\n");
  // A second resume finds nothing to drop.
  std::ostringstream again;
  EXPECT_EQ(resume_folder(dir_.string(), settings_, 1000, again).size(), 2u);
  EXPECT_EQ(again.str(), "");
}

}  // namespace
}  // namespace aimppi::cli
