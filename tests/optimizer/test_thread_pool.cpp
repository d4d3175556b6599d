#include <stdexcept>
#include <string>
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

namespace {
struct ThrowCtx {
  std::atomic<int> ran{0};
  int throw_from = 0;  // tasks >= this throw
};
void throwing_task(void* c, int task, int) {
  auto* ctx = static_cast<ThrowCtx*>(c);
  ctx->ran.fetch_add(1);
  if (task >= ctx->throw_from) throw std::runtime_error("task " + std::to_string(task) + " failed");
}
}  // namespace

// A task that throws on a worker thread reaches run()'s caller as that
// exception, whatever the thread count, and the pool stays usable.
TEST(ThreadPool, AnExceptionInATaskIsRethrownByRun) {
  for (int threads : {1, 2, 4}) {
    mppi::ThreadPool pool(threads);
    for (int round = 0; round < 50; ++round) {
      ThrowCtx ctx;
      ctx.throw_from = round % 2 == 0 ? 0 : 37;
      try {
        pool.run(&throwing_task, &ctx, 64);
        FAIL() << "no exception, threads " << threads;
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("failed"), std::string::npos);
      }
      EXPECT_LE(ctx.ran.load(), 64);
      EXPECT_GE(ctx.ran.load(), 1);
      Ctx ok;
      ok.hits.assign(20, 0);
      ok.worker.assign(20, -1);
      pool.run(&task, &ok, 20);  // the next job runs every task again
      for (int h : ok.hits) ASSERT_EQ(h, 1) << "threads " << threads;
    }
  }
}
