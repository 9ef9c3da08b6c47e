// What oneTBB's flow graph guarantees, told to ThreadSanitizer. Internal to the library.
//
// The graph hands messages from node to node and runs a serial node's bodies one after the
// other, through synchronization inside libtbb.so. Debian's libtbb is not built with
// ThreadSanitizer, so TSan sees none of it and would report every message and every serial
// body as a race. These annotations state exactly those guarantees, no more: a message's data
// is released by its sender and acquired by its receiver, a serial node's body acquires what
// its previous run released, and the graph's setup happens before its bodies. A race that the
// graph does not order (two lanes writing one object, say) is still reported. Without
// ThreadSanitizer every function here is empty.
//
// Threading: any thread. Lifetime: the addresses are only names; nothing is read or written.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define DRIFTFLOW_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define DRIFTFLOW_TSAN 1
#endif
#endif

#if defined(DRIFTFLOW_TSAN)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

#include <cstddef>
#include <type_traits>
#include <utility>

namespace driftflow::tsan {

// Before `p` (a message, or a node's state) passes to another thread through the graph.
inline void release(const void* p) {
#if defined(DRIFTFLOW_TSAN)
  __tsan_release(const_cast<void*>(p));
#else
  (void)p;
#endif
}

// When `p` arrives from another thread through the graph.
inline void acquire(const void* p) {
#if defined(DRIFTFLOW_TSAN)
  __tsan_acquire(const_cast<void*>(p));
#else
  (void)p;
#endif
}

// A value passed between threads through oneTBB's buffers (a node's queue, its cached item):
// each copy or move reads its source after whatever published it, and publishes itself, so the
// hand-off from buffer to buffer is seen. Costs nothing without ThreadSanitizer.
template <class T>
class Message : public T {
 public:
  Message() = default;  // holds nothing yet
  Message(std::nullptr_t) : T(nullptr) {}
  Message(T value) : T(std::move(value)) { release(this); }
  Message(const Message& other) : T((acquire(&other), static_cast<const T&>(other))) {
    release(this);
  }
  Message(Message&& other) noexcept : T((acquire(&other), static_cast<T&&>(other))) {
    release(this);
  }
  Message& operator=(const Message& other) {
    acquire(&other);
    T::operator=(static_cast<const T&>(other));
    release(this);
    return *this;
  }
  Message& operator=(Message&& other) noexcept {
    acquire(&other);
    T::operator=(static_cast<T&&>(other));
    release(this);
    return *this;
  }
};

// A parallel_for body: the copies oneTBB makes of it (one per piece of the range, made by the
// thread that splits) are published to the thread that runs them. Costs nothing without
// ThreadSanitizer.
template <class F>
class Published {
 public:
  explicit Published(F f) : f_(std::move(f)) { release(this); }
  Published(const Published& other) : f_(other.f_) { release(this); }
  Published& operator=(const Published&) = delete;
  template <class... A>
  void operator()(A&&... a) const {
    acquire(this);
    f_(std::forward<A>(a)...);
  }

 private:
  F f_;
};

// The marks of one graph: its setup happens before every body, and every body before the
// end of the run (the caller releases `setup` once the graph is wired and acquires `done` once
// it has ended).
struct GraphMarks {
  const char setup = 0, done = 0;
};

// For the length of a serial node's body: it runs after the graph's setup and after its node's
// previous body (`node`, any address that names the node), and before the end of the run.
class BodyScope {
 public:
  BodyScope(const GraphMarks& marks, const void* node) : marks_(marks), node_(node) {
    acquire(&marks_.setup);
    acquire(node_);
  }
  ~BodyScope() {
    release(node_);
    release(&marks_.done);
  }
  BodyScope(const BodyScope&) = delete;
  BodyScope& operator=(const BodyScope&) = delete;

 private:
  const GraphMarks& marks_;
  const void* node_;
};

// For the length of a body, data that the node that sent it released (a lane's samples in a
// chunk), released again for the next node when the body ends.
class Held {
 public:
  explicit Held(const void* p) : p_(p) { acquire(p_); }
  ~Held() { release(p_); }
  Held(const Held&) = delete;
  Held& operator=(const Held&) = delete;

 private:
  const void* p_;
};

}  // namespace driftflow::tsan
