#pragma once
/// The one small thread pool of smasim: independent pieces of work (a
/// sweep's cases, a study's runs) on the machine's cores. Each piece writes
/// only its own result slot and the caller writes files afterwards in its
/// fixed order, so results are bitwise the same on any number of threads
/// (every run is deterministic and shares no state with another).

#include <cstddef>
#include <functional>

namespace smasim::simulation {

/// The threads independent work uses by default: the hardware's
/// concurrency, at least 1.
unsigned hardware_threads();

/// Runs body(0), …, body(count − 1), each at most once, on up to `threads`
/// threads (the calling thread is one of them; threads ≤ 1: in order on the
/// calling thread). Indices are handed out in increasing order from one
/// counter (put the longest work first).
///
/// When a body throws, no further index is started; those running finish,
/// and the exception of the lowest index that threw is rethrown. That is
/// the exception a serial run would have stopped at: every lower index had
/// been started, so its own failure, if any, was seen.
void parallel_for(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& body);

}  // namespace smasim::simulation
