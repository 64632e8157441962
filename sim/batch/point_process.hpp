// A sweep point run in a worker process of its own (PointOptions::worker), for run_point.
#pragma once

#include "sim/batch/sweep.hpp"

namespace tracklab::session {

// Hands the job and the point to this thread's worker process (options.worker, started when
// there is none) and returns the row it sends back; a worker that dies, exits without a row or
// outlives options.run_timeout gives a failed row naming why (and is started again for the next
// point); a stop request kills it and gives an "interrupted" row. Never throws.
SweepRow run_point_in_process(const SweepSpec& spec, const SweepPoint& point,
                              const PointOptions& options);

}  // namespace tracklab::session
