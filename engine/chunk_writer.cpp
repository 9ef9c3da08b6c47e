#include "engine/chunk_writer.hpp"

#include "engine/saved_model.hpp"

namespace driftflow::graph {

ChunkWriter::ChunkWriter(RunState& run, const tsan::GraphMarks& marks,
                         std::function<void(std::size_t)> give_back)
    : run_(run),
      marks_(marks),
      give_back_(std::move(give_back)),
      pending_(run.sources.size()),
      next_seq_(run.sources.size(), 0),
      stopped_(run.sources.size(), false) {}

void ChunkWriter::operator()(const LaneBatch& b) {
  const tsan::BodyScope body(marks_, this);
  const tsan::Held lane_data(&b.chunk->lanes[b.k]);
  const std::size_t s = b.chunk->source;
  if (b.model) {
    run_.lanes[b.lane].model = b.model;
    // Fitted by every stage: saved once, as it will be loaded (engine/saved_model.hpp).
    if (!run_.spec.model_save.empty() && !b.failed) {
      try {
        const std::string& lane = run_.lanes[b.lane].info.name;
        save_model(model_file(run_.spec.model_save, lane), *b.model, lane, run_.model_options_text);
        run_.saved_models.push_back(model_file(run_.spec.model_save, lane).string());
      } catch (const std::exception& e) {
        run_.failure.set(std::string("saving a model: ") + e.what(), false, ErrorKind::io);
      }
    }
  }
  Pending& p = pending_[s][b.chunk->seq];
  p.chunk = b.chunk;
  p.failed = p.failed || b.failed;
  ++p.arrived;
  const std::size_t want = run_.info.lanes_of_source[s].size();
  auto& waiting = pending_[s];
  while (!waiting.empty() && waiting.begin()->first == next_seq_[s] &&
         waiting.begin()->second.arrived == want) {
    Pending done = std::move(waiting.begin()->second);
    waiting.erase(waiting.begin());
    ++next_seq_[s];
    stopped_[s] = stopped_[s] || done.failed;
    if (!stopped_[s]) {
      try {
        write(*done.chunk);
      } catch (const Error& e) {
        run_.failure.set(e.what(), false, ErrorKind::io);
        stopped_[s] = true;
      } catch (const std::exception& e) {
        run_.failure.set(std::string("writing the outputs failed: ") + e.what(), false,
                         error_kind(e) == ErrorKind::io ? ErrorKind::io : ErrorKind::internal);
        stopped_[s] = true;
      }
    }
    give_back_(s);
  }
}

void ChunkWriter::write(Chunk& c) {
  const auto& ids = run_.info.lanes_of_source[c.source];
  models_view_.assign(ids.size(), nullptr);
  for (std::size_t k = 0; k < ids.size(); ++k) models_view_[k] = run_.lanes[ids[k]].model.get();
  for (auto& sink : run_.sinks) sink->write(c, models_view_);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    bool& done = run_.lanes[ids[k]].compensated;
    for (std::size_t i = 0; i < c.lanes[k].size() && !done; ++i) done = compensated(c.lanes[k][i]);
  }
  run_.summary.rows_written[c.source] += c.rows();
  run_.samples_written.fetch_add(c.rows() * ids.size());
}

}  // namespace driftflow::graph
