// Zero heap allocations per sampler call after setup: prepare() and every
// way of running the groups. This executable interposes the C allocation
// functions (glibc exposes the real ones as __libc_*), so every allocation of
// the process is counted: operator new, Eigen, the standard library, oneTBB.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>

#include "engine/dense.hpp"
#include "engine/sampler.hpp"
#include "support/alloc_counter.hpp"
#include "support/engine_scene.hpp"
#include "support/model_writer.hpp"

using aimppi::testing::g_allocations;
using aimppi::testing::g_counting;

namespace aimppi::engine {
namespace {

TEST(EngineAllocations, NoneAfterSetup) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  // Sizes large enough that Eigen takes its blocked product path.
  ModelArch a = test::small_arch(300);
  a.d = 64;
  a.heads = 4;
  a.ffn = 128;
  a.edge_hidden = 16;
  a.window = 4;
  a.map_neighbours = 8;
  a.agent_neighbours = 6;
  const auto bytes = test::random_model_bytes(a, 5);
  Model model;
  ASSERT_TRUE(Model::from_bytes(bytes.data(), bytes.size(), &model).is_ok());
  Vocabulary vocab;
  ASSERT_TRUE(Vocabulary::create(model.weights().vocab_poses, a.vocab, 4.8f, 2.0f, &vocab).is_ok());
  for (const DenseKernels* k : usable_dense_kernels()) {
    for (bool greedy : {false, true}) {
      SamplerOptions o;
      o.groups = 3;
      o.rollouts = 8;
      o.max_agents = 9;
      o.max_map_segments = 256;
      o.history_steps = 2;
      o.future_steps = 8;
      o.workers = 2;
      o.greedy = greedy;
      o.top_k = greedy ? 0 : 8;
      o.isa = k->isa;
      Sampler s(model, o);
      ASSERT_TRUE(s.setup_status().is_ok());
      const test::TestScene sc =
          test::make_scene(vocab, 9, o.history_steps, o.future_steps, o.groups, 3);
      const SamplerInput in = sc.input(1);  // spans: copying does not allocate
      tbb::task_arena arena(2);
      for (int c = 0; c < 2; ++c) {  // warm-up: worker threads and task pools
        ASSERT_TRUE(s.prepare(in).is_ok());
        arena.execute([&] { (void)s.run_parallel(); });
      }
      g_allocations = 0;
      g_counting = true;
      for (int c = 0; c < 2; ++c) {
        (void)s.prepare(in);
        arena.execute([&] { (void)s.run_parallel(); });
        (void)s.prepare(in);
        (void)s.run_serial();
      }
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0) << k->isa << (greedy ? " greedy" : " top-k");
    }
  }
#endif
}

TEST(EngineAllocations, CounterSeesAllocations) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  g_allocations = 0;
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
#endif
}

}  // namespace
}  // namespace aimppi::engine
