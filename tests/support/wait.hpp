// Waiting on a condition under a deadline: a test never guesses how long something takes, so a
// loaded machine makes it slower, not wrong.
#pragma once

#include <chrono>
#include <thread>

namespace tracklab::test {

// Polls `ready` every `poll` until it holds or `limit` passes; whether it held.
template <class Ready>
bool wait_until(Ready ready, std::chrono::milliseconds limit = std::chrono::seconds(30),
                std::chrono::milliseconds poll = std::chrono::milliseconds(2)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!ready()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(poll);
  }
  return true;
}

}  // namespace tracklab::test
