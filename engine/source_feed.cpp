#include "engine/source_feed.hpp"

namespace driftflow::graph {

namespace flow = tbb::flow;

SourceFeed::SourceFeed(flow::graph& g, RunState& run, std::size_t source,
                       flow::receiver<ChunkPtr>& split, const tsan::GraphMarks& marks)
    : g_(g), run_(run), source_(source), split_(split), marks_(marks) {
  if (run_.sources[source_]->live()) {
    slots_ = std::make_unique<std::counting_semaphore<1024>>(
        static_cast<std::ptrdiff_t>(run_.spec.in_flight));
    return;
  }
  input_ = std::make_unique<flow::input_node<ChunkPtr>>(g, [this](tbb::flow_control& fc) {
    const tsan::BodyScope body(marks_, &seq_);
    ChunkPtr c = read();
    if (!c) {
      fc.stop();
      return ChunkPtr(nullptr);
    }
    tsan::release(c.get());
    ++seq_;
    rows_ += c->rows();
    return c;
  });
  limiter_ = std::make_unique<flow::limiter_node<ChunkPtr>>(g, run_.spec.in_flight);
  flow::make_edge(*input_, *limiter_);
  flow::make_edge(*limiter_, split_);
}

ChunkPtr SourceFeed::read() {
  Source& source = *run_.sources[source_];
  auto c = std::make_shared<Chunk>();
  c->source = source_;
  c->seq = seq_;
  c->first_row = rows_;
  try {
    if (run_.stop.load() || !source.next(*c)) return nullptr;
  } catch (const Error& e) {
    run_.failure.set(e.what(), true, error_kind(e), e.sample());
    return nullptr;
  } catch (const std::exception& e) {
    run_.failure.set(source.where() + ": " + e.what(), false, ErrorKind::io);
    return nullptr;
  }
  return c;
}

void SourceFeed::start() {
  if (input_) {
    input_->activate();
    return;
  }
  g_.reserve_wait();
  device_ = std::thread([this] { feed_device(); });
}

void SourceFeed::feed_device() {
  const std::atomic<bool>& stop = run_.stop;
  while (true) {
    // A slot in the graph, waiting in short steps so a stop is seen.
    while (!slots_->try_acquire_for(std::chrono::milliseconds(50))) {
      if (stop.load()) break;
    }
    if (stop.load()) break;
    ChunkPtr c = read();
    if (!c) {
      slots_->release();
      break;
    }
    ++seq_;
    rows_ += c->rows();
    tsan::release(c.get());
    split_.try_put(c);
  }
  g_.release_wait();
}

void SourceFeed::give_back() {
  if (limiter_) {
    limiter_->decrementer().try_put(flow::continue_msg());
  } else {
    slots_->release();
  }
}

void SourceFeed::join() {
  if (device_.joinable()) device_.join();
}

}  // namespace driftflow::graph
