// Happens-before annotations for ThreadSanitizer builds.
//
// oneTBB orders the tasks of a flow graph (an edge's predecessor body ends
// before its successor's starts; wait_for_all() returns after every body)
// inside libtbb, which is not instrumented: ThreadSanitizer cannot see that
// ordering and reports every hand-over of data between tasks as a race. The
// graph and parallel_for call sites state the ordering TBB guarantees with
// these calls, so that the reports left are races the graph does not order.
// Outside ThreadSanitizer builds they compile to nothing.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define AIMPPI_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define AIMPPI_TSAN 1
#endif
#endif

#ifdef AIMPPI_TSAN
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace aimppi::detail {

// Everything before hb_release(token) happens before what follows a later
// hb_acquire(token) on another thread.
inline void hb_release(const void* token) {
#ifdef AIMPPI_TSAN
  __tsan_release(const_cast<void*>(token));
#else
  (void)token;
#endif
}
inline void hb_acquire(const void* token) {
#ifdef AIMPPI_TSAN
  __tsan_acquire(const_cast<void*>(token));
#else
  (void)token;
#endif
}

// Released before a graph starts and acquired first by every body: a body's
// first read of its own closure (written when the graph was built) must be
// ordered after the build, before the body can read the per-node tokens it
// holds. Shared by all graphs (an over-approximation only across planners).
inline char g_hb_graph_start = 0;

// A task body: acquires its predecessors' tokens on entry (the caller does),
// releases its own on every way out.
class HbTask {
 public:
  explicit HbTask(const void* own) : own_(own) {}
  ~HbTask() { hb_release(own_); }
  HbTask(const HbTask&) = delete;
  HbTask& operator=(const HbTask&) = delete;

 private:
  const void* own_;
};

}  // namespace aimppi::detail
