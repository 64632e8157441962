#include "sim/batch/mpi_runner.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sim/core/format.hpp"

namespace tracklab::session::mpi {
namespace {

// Messages. Rank 0 broadcasts a job (text; empty: release) to start every run(); then a
// worker's main thread sends kRequest (empty) and gets kAssign (a point, or empty: no more),
// sends kRow for each finished point and kIdle once it has nothing running and nothing to get.
constexpr int kRequest = 1, kAssign = 2, kRow = 3, kIdle = 4;

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

void send_text(const std::string& text, int dest, int tag) {
  check(MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD),
        "MPI_Send");
}

std::string recv_text(int source, int tag, MPI_Status* status_out = nullptr) {
  MPI_Status status;
  // Polled with a nap, not MPI_Probe: Open MPI's blocking calls spin, and a rank waiting for its
  // next point would take a core from the worker threads doing the runs.
  auto nap = std::chrono::microseconds(100);
  for (int flag = 0;;) {
    check(MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    if (flag) break;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(5000));
  }
  int n = 0;
  MPI_Get_count(&status, MPI_CHAR, &n);
  std::string text(static_cast<std::size_t>(n), '\0');
  check(MPI_Recv(text.data(), n, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE),
        "MPI_Recv");
  if (status_out) *status_out = status;
  return text;
}

// A broadcast waited for with naps: a rank that has finished its share waits here for the next
// job or its release, possibly for as long as rank 0's own runs take, and Open MPI's blocking
// MPI_Bcast would spin a core all that time. The nap grows to 20 ms: a job starts at most that
// late.
void bcast_wait(void* data, int count, MPI_Datatype type) {
  MPI_Request request;
  check(MPI_Ibcast(data, count, type, 0, MPI_COMM_WORLD, &request), "MPI_Ibcast");
  auto nap = std::chrono::microseconds(100);
  for (int done = 0;;) {
    check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
    if (done) return;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
}

void bcast_text(std::string& text) {
  long long n = static_cast<long long>(text.size());
  bcast_wait(&n, 1, MPI_LONG_LONG);
  text.resize(static_cast<std::size_t>(n));
  if (n > 0) bcast_wait(text.data(), static_cast<int>(n), MPI_CHAR);
}

class Rank0Runner final : public PointRunner {
 public:
  Rank0Runner(int size, unsigned jobs, std::vector<std::string> worker)
      : size_(size), jobs_(jobs), worker_(std::move(worker)) {}
  ~Rank0Runner() override {
    std::string release;  // empty job: serve() returns
    try {
      bcast_text(release);
    } catch (...) {
    }
  }

  void run(const SweepSpec& spec, const std::vector<SweepPoint>& points, const PointOptions& given,
           const std::function<void(const SweepRow&)>& done) override {
    PointOptions options = given;
    if (options.worker.empty()) options.worker = worker_;
    std::string job = job_to_text(spec, options);
    bcast_text(job);

    // The pool both this rank's threads and the other ranks draw from.
    std::mutex mutex;
    std::size_t next = 0;
    auto take = [&]() -> std::ptrdiff_t {
      const std::lock_guard lock(mutex);
      if (options.stop.stop_requested() || aborted_ || next >= points.size()) return -1;
      return static_cast<std::ptrdiff_t>(next++);
    };
    std::deque<SweepRow> local_rows;
    bool local_running = true;
    std::exception_ptr error;
    std::jthread local([&] {
      // This rank's own threads take points from the same pool, through a one-point list each.
      const unsigned n = jobs_ ? jobs_ : std::max(1u, std::thread::hardware_concurrency());
      std::vector<std::jthread> threads;
      for (unsigned t = 0; t < n; ++t)
        threads.emplace_back([&] {
          for (std::ptrdiff_t i; (i = take()) >= 0;) {
            SweepRow row = run_point(spec, points[static_cast<std::size_t>(i)], options);
            if (row.status == "interrupted") continue;
            const std::lock_guard lock(mutex);
            local_rows.push_back(std::move(row));
          }
        });
      threads.clear();
      const std::lock_guard lock(mutex);
      local_running = false;
    });

    auto deliver = [&](const SweepRow& row) {
      if (error) return;
      try {
        done(row);
      } catch (...) {
        error = std::current_exception();
        const std::lock_guard lock(mutex);
        aborted_ = true;
      }
    };
    int active = size_ - 1;
    auto nap = std::chrono::microseconds(100);  // grows while nothing arrives, as in recv_text
    for (;;) {
      std::deque<SweepRow> batch;
      bool running = false;
      {
        const std::lock_guard lock(mutex);
        batch.swap(local_rows);
        running = local_running;
      }
      for (const SweepRow& row : batch) deliver(row);
      if (!running && active == 0) {
        const std::lock_guard lock(mutex);
        if (local_rows.empty()) break;
        continue;
      }
      int flag = 0;
      MPI_Status status;
      check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
      if (!flag) {
        std::this_thread::sleep_for(nap);
        nap = std::min(nap * 2, std::chrono::microseconds(5000));
        continue;
      }
      nap = std::chrono::microseconds(100);
      const std::string text = recv_text(status.MPI_SOURCE, status.MPI_TAG);
      if (status.MPI_TAG == kRequest) {
        const std::ptrdiff_t i = take();
        send_text(
            i < 0 ? std::string()
                  : point_to_text(static_cast<std::size_t>(i), points[static_cast<std::size_t>(i)]),
            status.MPI_SOURCE, kAssign);
      } else if (status.MPI_TAG == kRow) {
        const auto newline = text.find('\n');
        const std::size_t position = std::strtoull(text.substr(0, newline).c_str(), nullptr, 10);
        if (position >= points.size())
          throw std::runtime_error("MPI: rank " + std::to_string(status.MPI_SOURCE) +
                                   " sent a row for an unknown point");
        deliver(row_from_text(text.substr(newline + 1), points[position]));
      } else if (status.MPI_TAG == kIdle) {
        --active;
      }
    }
    local.join();
    if (error) std::rethrow_exception(error);
  }

 private:
  int size_;
  unsigned jobs_;
  std::vector<std::string> worker_;
  bool aborted_ = false;  // done() threw: hand out nothing more (guarded by the pool's mutex)
};

}  // namespace

Session::Session() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() {
  MPI_Finalize();
}

std::unique_ptr<PointRunner> make_rank0_runner(const Session& session, unsigned jobs,
                                               std::vector<std::string> worker) {
  return std::make_unique<Rank0Runner>(session.size(), jobs, std::move(worker));
}

void serve(const Session&, unsigned jobs, std::stop_token stop) {
  const unsigned slots = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  for (;;) {
    std::string job;
    bcast_text(job);
    if (job.empty()) return;
    SweepSpec spec;
    PointOptions options;
    job_from_text(job, spec, options);
    options.stop = stop;

    struct Finished {
      std::size_t position;
      SweepRow row;
    };
    std::mutex mutex;
    std::condition_variable work, ready;
    std::deque<std::pair<std::size_t, SweepPoint>> assigned;
    std::deque<Finished> finished;
    bool closing = false;
    std::vector<std::jthread> pool;
    for (unsigned t = 0; t < slots; ++t)
      pool.emplace_back([&] {
        for (;;) {
          std::pair<std::size_t, SweepPoint> item;
          {
            std::unique_lock lock(mutex);
            work.wait(lock, [&] { return !assigned.empty() || closing; });
            if (assigned.empty()) return;
            item = std::move(assigned.front());
            assigned.pop_front();
          }
          SweepRow row = run_point(spec, item.second, options);
          const std::lock_guard lock(mutex);
          finished.push_back({item.first, std::move(row)});
          ready.notify_one();
        }
      });
    unsigned in_flight = 0;
    bool more = true;
    for (;;) {
      // Only as many points as free threads: the rest stay with rank 0 for whoever is free.
      while (more && in_flight < slots && !stop.stop_requested()) {
        send_text({}, 0, kRequest);
        const std::string answer = recv_text(0, kAssign);
        if (answer.empty()) {
          more = false;
          break;
        }
        std::pair<std::size_t, SweepPoint> item;
        item.first = point_from_text(answer, item.second);
        ++in_flight;
        const std::lock_guard lock(mutex);
        assigned.push_back(std::move(item));
        work.notify_one();
      }
      if (stop.stop_requested()) more = false;
      if (in_flight == 0) break;
      std::deque<Finished> batch;
      {
        std::unique_lock lock(mutex);
        ready.wait(lock, [&] { return !finished.empty(); });
        batch.swap(finished);
      }
      for (const Finished& f : batch) {
        --in_flight;
        if (f.row.status == "interrupted") continue;
        send_text(std::to_string(f.position) + "\n" + row_to_text(f.row), 0, kRow);
      }
    }
    {
      const std::lock_guard lock(mutex);
      closing = true;
      work.notify_all();
    }
    pool.clear();
    send_text({}, 0, kIdle);
  }
}

}  // namespace tracklab::session::mpi
