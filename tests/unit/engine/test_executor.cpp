#include <atomic>
#include <catch2/catch.hpp>
#include <stdexcept>
#include <vector>

#include "engine/common/executor.hpp"

using namespace asr;

TEST_CASE("an executor runs every task exactly once and waits for all", "[executor]") {
  ThreadPool pool(3);
  for (Executor* ex : {&inline_executor(), static_cast<Executor*>(&pool)}) {
    for (std::size_t n : {0u, 1u, 2u, 7u, 1000u}) {
      std::vector<std::atomic<int>> runs(n);
      ex->run(n, [&](std::size_t i) { runs[i].fetch_add(1); });
      for (std::size_t i = 0; i < n; ++i) CHECK(runs[i].load() == 1);
    }
  }
  CHECK(pool.concurrency() == 3);
  CHECK(inline_executor().concurrency() == 1);
}

TEST_CASE("a task's exception reaches the caller after the other tasks ended", "[executor]") {
  ThreadPool pool(4);
  std::atomic<int> finished{0};
  CHECK_THROWS_AS(pool.run(64,
                           [&](std::size_t i) {
                             if (i == 5) throw std::runtime_error("task 5");
                             finished.fetch_add(1);
                           }),
                  std::runtime_error);
  CHECK(finished.load() == 63);  // nothing still runs once run() has returned
}

TEST_CASE("a run from inside a task completes even when every thread is busy", "[executor]") {
  ThreadPool pool(2);
  std::atomic<int> inner{0};
  pool.run(4, [&](std::size_t) { pool.run(8, [&](std::size_t) { inner.fetch_add(1); }); });
  CHECK(inner.load() == 32);
}
