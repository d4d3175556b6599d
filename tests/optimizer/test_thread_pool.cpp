#include <atomic>
#include <vector>

#include <gtest/gtest.h>

#include "thread_pool.hpp"

namespace {
struct Ctx {
  std::vector<int> hits;
  std::vector<int> worker;
};
void task(void* c, int i, int w) {
  auto* ctx = static_cast<Ctx*>(c);
  ctx->hits[i] += 1;
  ctx->worker[i] = w;
}
}  // namespace

TEST(ThreadPool, EveryTaskRunsExactlyOnceOverManyDispatches) {
  for (int threads : {1, 2, 4}) {
    mppi::ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    Ctx ctx;
    for (int round = 0; round < 300; ++round) {
      const int n = 1 + round % 97;
      ctx.hits.assign(n, 0);
      ctx.worker.assign(n, -1);
      pool.run(&task, &ctx, n);
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(ctx.hits[i], 1) << "threads " << threads << " round " << round << " task " << i;
        ASSERT_GE(ctx.worker[i], 0);
        ASSERT_LT(ctx.worker[i], threads);
      }
    }
  }
}

TEST(ThreadPool, ZeroMeansAllCores) {
  mppi::ThreadPool pool(0);
  EXPECT_GE(pool.size(), 1);
  Ctx ctx;
  ctx.hits.assign(10, 0);
  ctx.worker.assign(10, -1);
  pool.run(&task, &ctx, 10);
  for (int h : ctx.hits) EXPECT_EQ(h, 1);
}
