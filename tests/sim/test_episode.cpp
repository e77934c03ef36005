// Episodes: the same seed gives the same episode bit for bit (in memory and
// on disk), data generation is deterministic whatever the thread count, and a
// failing controller yields an error, never a half-run result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aimppi/sim/datagen.hpp"
#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/npz.hpp"

namespace aimppi::sim {
namespace {

namespace fs = std::filesystem;

EpisodeLog run(ScenarioKind kind, std::uint64_t seed, PolicyKind policy, Scenario* sc) {
  ScenarioConfig c = default_config(kind);
  c.seed = seed;
  EXPECT_TRUE(build_scenario(c, sc).is_ok());
  Rng rng(seed);
  auto p = make_policy(policy, draw_policy_options(policy, c.time_limit, rng));
  EpisodeLog log;
  EXPECT_TRUE(run_episode(*sc, *p, RunOptions(), seed, &log).is_ok());
  return log;
}

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Episode, SameSeedSameEpisodeBitForBit) {
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    for (auto policy : {PolicyKind::kRandom, PolicyKind::kProbe}) {
      Scenario sa, sb;
      const EpisodeLog a = run(kind, 11, policy, &sa);
      const EpisodeLog b = run(kind, 11, policy, &sb);
      ASSERT_EQ(a.num_steps, b.num_steps);
      EXPECT_TRUE(same_bits(a.ego, b.ego));
      EXPECT_TRUE(same_bits(a.agents, b.agents));
      EXPECT_TRUE(same_bits(a.control, b.control));
      EXPECT_TRUE(same_bits(a.agent_mode, b.agent_mode));
      EXPECT_TRUE(same_bits(a.reports, b.reports));
      const auto dir = fs::path(testing::TempDir());
      ASSERT_TRUE(write_episode((dir / "a.npz").string(), sa, a).is_ok());
      ASSERT_TRUE(write_episode((dir / "b.npz").string(), sb, b).is_ok());
      EXPECT_EQ(slurp(dir / "a.npz"), slurp(dir / "b.npz"));
      // A different seed gives a different episode.
      Scenario sc;
      const EpisodeLog c = run(kind, 12, policy, &sc);
      EXPECT_FALSE(c.num_steps == a.num_steps && same_bits(a.agents, c.agents));
    }
  }
}

TEST(Episode, LogShapesAndTermination) {
  Scenario sc;
  const EpisodeLog log = run(ScenarioKind::kOnrampMerge, 3, PolicyKind::kLaneFollow, &sc);
  const std::size_t K = static_cast<std::size_t>(log.num_steps);
  EXPECT_EQ(log.time.size(), K);
  EXPECT_EQ(log.ego.size(), K);
  EXPECT_EQ(log.control.size(), K);
  EXPECT_EQ(log.agents.size(), K * log.num_agents);
  EXPECT_EQ(log.agent_mode.size(), K * log.num_agents);
  EXPECT_EQ(log.reports.size(), K * log.report_channels.size());
  EXPECT_DOUBLE_EQ(log.dt, 0.1);
  EXPECT_LE(log.time.back(), sc.config.time_limit + 1e-9);
  if (log.termination == Termination::kTaskDone) {
    EXPECT_GE(log.task_step, 0);
    EXPECT_EQ(log.num_steps - 1, log.task_step + 10 + 20);  // 1 s held + 2 s after
  }
  EXPECT_TRUE(log.policy_independent);
}

class NanController final : public EgoController {
 public:
  std::string name() const override { return "nan"; }
  Status reset(const EgoTask&, std::uint64_t) override { return Status::ok(); }
  Status act(const Observation& obs, Control* u, ControllerReport*) override {
    u->accel = obs.step == 5 ? std::nan("") : 0.0;
    return Status::ok();
  }
};

class FailingController final : public EgoController {
 public:
  std::string name() const override { return "failing"; }
  Status reset(const EgoTask&, std::uint64_t) override { return Status::ok(); }
  Status act(const Observation&, Control*, ControllerReport*) override {
    return Status(StatusCode::kInternal, "no plan");
  }
};

TEST(Episode, ControllerFailuresAreErrorsAndNothingHalfRunIsReported) {
  Scenario sc;
  ASSERT_TRUE(build_scenario(default_config(ScenarioKind::kLeftTurn), &sc).is_ok());
  EpisodeLog log;
  log.num_steps = -7;  // sentinel: must stay untouched
  NanController nan;
  Status s = run_episode(sc, nan, RunOptions(), 1, &log);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("non-finite control"), std::string_view::npos);
  EXPECT_NE(s.message().find("t = 0.5 s"), std::string_view::npos);
  EXPECT_EQ(log.num_steps, -7);
  FailingController failing;
  s = run_episode(sc, failing, RunOptions(), 1, &log);
  EXPECT_NE(s.message().find("controller 'failing'"), std::string_view::npos);
  EXPECT_EQ(log.num_steps, -7);
}

TEST(Npz, ArchiveStructure) {
  NpzWriter w;
  w.add_f64("x", {2, 3}, {1, 2, 3, 4, 5, 6});
  w.add_text("meta", "{}");
  const auto b = w.bytes();
  ASSERT_GT(b.size(), 22u);
  EXPECT_EQ(b[0], 'P');
  EXPECT_EQ(b[1], 'K');
  const std::string s(b.begin(), b.end());
  EXPECT_NE(s.find("x.npy"), std::string::npos);
  EXPECT_NE(s.find("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"),
            std::string::npos);
  EXPECT_NE(s.find("'shape': (2,), }"), std::string::npos);
  // The .npy data of every member starts on a 64-byte boundary of its header.
  const std::size_t magic = s.find("\x93NUMPY");
  ASSERT_NE(magic, std::string::npos);
  const std::size_t header_len = b[magic + 8] | (b[magic + 9] << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>("123456789"), 9), 0xcbf43926u);
}

TEST(DataGen, SameFilesWhateverTheThreadCount) {
  DataGenOptions o;
  o.episodes = 9;
  o.seed = 5;
  const auto base = fs::path(testing::TempDir()) / "aimppi_datagen_test";
  fs::remove_all(base);
  o.out_dir = (base / "t1").string();
  o.threads = 1;
  DataGenSummary s1, s2;
  int calls = 0;
  ASSERT_TRUE(generate_dataset(
                  o,
                  [&](int done, int total) {
                    ++calls;
                    EXPECT_LE(done, total);
                  },
                  &s1)
                  .is_ok());
  EXPECT_EQ(calls, 9);
  o.out_dir = (base / "t2").string();
  o.threads = 2;
  ASSERT_TRUE(generate_dataset(o, nullptr, &s2).is_ok());
  EXPECT_EQ(s1.episodes, 9);
  EXPECT_EQ(s1.per_scenario[0] + s1.per_scenario[1] + s1.per_scenario[2], 9);
  EXPECT_EQ(s1.train + s1.val + s1.test, 9);
  EXPECT_EQ(slurp(base / "t1" / "manifest.csv"), slurp(base / "t2" / "manifest.csv"));
  EXPECT_EQ(slurp(base / "t1" / "dataset.json"), slurp(base / "t2" / "dataset.json"));
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(base / "t1")) {
    if (e.path().extension() != ".npz") continue;
    ++files;
    const auto other = base / "t2" / fs::relative(e.path(), base / "t1");
    EXPECT_EQ(slurp(e.path()), slurp(other)) << e.path();
  }
  EXPECT_EQ(files, 9);
  fs::remove_all(base);
}

TEST(DataGen, AShardHoldsTheWholeSetsFiles) {
  DataGenOptions o;
  o.episodes = 5;
  o.seed = 5;
  o.threads = 1;
  const auto base = fs::path(testing::TempDir()) / "aimppi_datagen_shard_test";
  fs::remove_all(base);
  o.out_dir = (base / "whole").string();
  ASSERT_TRUE(generate_dataset(o, nullptr, nullptr).is_ok());
  DataGenOptions shard = o;
  shard.out_dir = (base / "shard").string();
  shard.first_index = 3;
  shard.episodes = 2;
  ASSERT_TRUE(generate_dataset(shard, nullptr, nullptr).is_ok());
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(base / "shard")) {
    if (e.path().extension() != ".npz") continue;
    ++files;
    const auto rel = fs::relative(e.path(), base / "shard");
    EXPECT_TRUE(rel.filename() == "ep_0000003.npz" || rel.filename() == "ep_0000004.npz") << rel;
    EXPECT_EQ(slurp(e.path()), slurp(base / "whole" / rel)) << rel;
  }
  EXPECT_EQ(files, 2);
  shard.first_index = 10000000 - 1;
  EXPECT_EQ(shard.validate().code(), StatusCode::kInvalidOption);
  shard.first_index = -1;
  EXPECT_EQ(shard.validate().code(), StatusCode::kInvalidOption);
  fs::remove_all(base);
}

TEST(DataGen, SpecsAreDrawnFromTheSeedAndSplitBySeed) {
  DataGenOptions o;
  o.seed = 9;
  int independent = 0, splits[3] = {0, 0, 0};
  for (int i = 0; i < 600; ++i) {
    const EpisodeSpec a = draw_episode_spec(o, i);
    const EpisodeSpec b = draw_episode_spec(o, i);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(scenario_to_json(a.config), scenario_to_json(b.config));
    EXPECT_TRUE(a.config.validate().is_ok()) << i << ": " << a.config.validate().message();
    EXPECT_TRUE(a.policy_options.validate().is_ok());
    independent += is_agent_independent(a.policy);
    splits[a.split == "train" ? 0 : a.split == "val" ? 1 : 2]++;
  }
  EXPECT_GT(independent, 600 * 0.5);  // the agent-independent share dominates
  EXPECT_NEAR(splits[0] / 600.0, 0.8, 0.06);
  EXPECT_NEAR(splits[1] / 600.0, 0.1, 0.04);
  DataGenOptions bad = o;
  bad.episodes = 0;
  bad.out_dir = "/tmp/x";
  EXPECT_NE(bad.validate().message().find("datagen.episodes = 0"), std::string_view::npos);
}

}  // namespace
}  // namespace aimppi::sim
