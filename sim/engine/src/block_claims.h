#pragma once
// Which force blocks (neighbor.h) each thread runs in one force evaluation (internal). Threads
// 2p and 2p+1 share segment p of the blocks: the first walks forward from the segment's start,
// the second backward from its end, each taking the next block nobody has taken, until they
// meet. A thread that runs slower (a busier core, a colder cache) takes fewer blocks; the
// meeting point moves by a block or so from one evaluation to the next, so each thread keeps
// most of its blocks, and their data in its cache. With one thread: every block, in order.
// The bits do not depend on who ran a block (neighbor.h), so the balance costs no
// reproducibility.
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace tumbler::sim::detail {

class BlockClaims {
 public:
  // Room for `blocks` blocks (none taken); call from one thread while no other claims.
  void Reset(int blocks) {
    if (blocks > capacity_) {
      taken_ = std::make_unique<Tag[]>(blocks);
      capacity_ = blocks;
    }
    blocks_ = blocks;
  }

  // Thread t of nt, in evaluation `epoch` (> 0, larger than in every earlier evaluation, the
  // same in every thread): run(b) on every block the thread takes, in the order taken; appends
  // them to `mine`.
  template <class Run>
  void Take(int t, int nt, std::int64_t epoch, std::vector<int>& mine, Run&& run) {
    const int segments = (nt + 1) / 2, seg = t / 2;
    const int begin = static_cast<int>(static_cast<long long>(blocks_) * seg / segments);
    const int end = static_cast<int>(static_cast<long long>(blocks_) * (seg + 1) / segments);
    const bool forward = t % 2 == 0;
    for (int k = 0; k < end - begin; ++k) {
      const int b = forward ? begin + k : end - 1 - k;
      if (taken_[b].epoch.exchange(epoch, std::memory_order_acq_rel) == epoch) return;  // taken
      mine.push_back(b);
      run(b);
    }
  }

 private:
  struct alignas(64) Tag {               // one cache line each: a claim never stalls the other walker
    std::atomic<std::int64_t> epoch{0};  // of the evaluation that last took the block
  };
  std::unique_ptr<Tag[]> taken_;
  int capacity_ = 0, blocks_ = 0;
};

}  // namespace tumbler::sim::detail
